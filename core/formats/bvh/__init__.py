"""BVH (Biovision hierarchy) files: the reader and writer (:mod:`.reader`), the names of
third-party conventions (:mod:`.mapping`), the conversion to and from our model
(:mod:`.convert`) and the registry entry (:mod:`.format`).

Kept free of imports so that :mod:`core.skeletons` can read the parsed tree
(:mod:`.reader`) without loading the conversion, which builds on :mod:`core.skeletons`.
"""
