"""The shipped object catalogs (YAML data, read with ``importlib.resources``): ``default.yaml`` (the papers'
objects) and ``unseen.yaml`` (objects never collected, for generalisation)."""
