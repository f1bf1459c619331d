"""labkit.control"""
