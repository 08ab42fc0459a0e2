"""File formats: one registry (:mod:`core.formats.registry`) of the formats the app, the
CLI and the batch read and write, one module per format (:mod:`.clip`, :mod:`.bvh`,
:mod:`.character`, :mod:`.library`).  Sits above :mod:`core.model` and
:mod:`core.skeletons`: the BVH reader and its conversion to our model live here.

Add a format: a module with ``FORMAT = Format(...)`` and its name in
:data:`core.formats.registry.PRODUCT`.
"""

from .registry import (OPERATIONS, PRODUCT, Format, Loaded, file_filter, find_format,  # noqa: F401
                       format_for, formats, help_text, load_character, load_library, load_motion,
                       register, registered, rig_format, save_motion, suffixes, unregister)
