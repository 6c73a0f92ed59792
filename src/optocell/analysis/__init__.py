"""optocell.analysis"""
