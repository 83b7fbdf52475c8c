"""The curriculum library inside other engines: :mod:`hacl.integrations.mjlab` (imported only where mjlab is)."""
