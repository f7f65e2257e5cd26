"""The protocol's tools that touch the operating system: the code generator (writes
``protocol/generated/``), the C builds and the cffi test binding, the codec benchmark and the
README tables. ``protocol`` itself does no I/O."""
