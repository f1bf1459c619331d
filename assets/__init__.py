"""labkit's package data, installed as ``labkit.assets``: the JACO URDF and the scene files.

Read it with :mod:`labkit.resources` (``importlib.resources``), never by walking up from
a source file, so that a wheel install finds it as well as the editable checkout.
"""
