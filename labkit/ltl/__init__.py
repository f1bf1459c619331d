"""labkit.ltl"""
