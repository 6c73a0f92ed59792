"""optocell.fit"""
