"""Live capture from a data glove and a position tracker, and faithful device emulators.

Layers (each importable without the others' hardware):

* wire protocols, one module per device -- :mod:`.cyberglove`, :mod:`.fastrak`,
  :mod:`.flock`: a pure incremental parser (``feed(bytes) -> records``, never
  raises, counts damage in :class:`.stats.StreamStats`) and a pyserial driver;
* emulators speaking the same protocols on a pty -- :mod:`.emulator`,
  :mod:`.emu_cyberglove`, :mod:`.emu_fastrak`, :mod:`.emu_flock`, driven by
  :mod:`.motion`;
* body models -- :mod:`.handmodel` (glove sensors <-> hand DOF, calibration),
  :mod:`.armmodel` (tracker sensors <-> arm DOF, body alignment);
* :mod:`.session` -- reader threads, one clock, synchronisation, recording;
* :mod:`.devices` -- names used on the command line (``cyberglove:PORT``).

See ``docs/capture.md``.
"""
