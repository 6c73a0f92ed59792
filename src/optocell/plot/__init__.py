"""optocell.plot"""
