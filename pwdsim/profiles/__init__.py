"""Stage 1, profiles: a person described as a file, read strictly and checked.

``model`` holds the format (pydantic), ``yamlio`` the strict YAML reader that keeps every
key's line and column, ``diagnostics`` the messages, ``check`` the paper's rules and the
loaders (``load_profile``, ``check_paths``), ``builtin`` where the built-in users live,
``template`` and ``schema`` what ``pwdsim new`` and ``pwdsim schema`` write. Nothing here
simulates; it imports only ``pwdsim.errors`` and ``pwdsim.vocab`` from outside.
"""
