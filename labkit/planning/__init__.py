"""labkit.planning"""
