"""The ``hexa`` command line: thin modules over the library, one per command."""
