"""Problems a user would bring: each module defines ``PROBLEM`` like the built-ins and is
discovered by name (``workbench compare cartpole``), or loaded by path (``workbench compare
problems/examples/cartpole.py``)."""
