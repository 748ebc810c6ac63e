"""The ``terrainnav`` command line: thin commands over the library."""
