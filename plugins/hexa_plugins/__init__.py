"""hexa's built-in plugins, each module registered through the ``hexa`` entry-point group."""
