"""glTF 2.0 and VRM avatars: reading (:mod:`.reader`), the character (:mod:`.convert`, :mod:`.surface`), animation export (:mod:`.export`); registry entry in :mod:`.format`."""
