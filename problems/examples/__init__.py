"""Problems a user would bring (issue 13): each module defines ``PROBLEM`` like the built-ins and
is discovered by name (``workbench compare cartpole``)."""
