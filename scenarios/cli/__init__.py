"""The ``ctwin`` command line: ``registry`` (command names → modules; a leaf), ``common``
(the scenarios' shared arguments, run, write and log), ``main`` (the entry point)."""
