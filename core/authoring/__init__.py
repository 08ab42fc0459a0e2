"""Authoring of the standard sign library on Joe: hand shapes, keyframe posing, the generator.

* :mod:`.handshapes` -- named hand shapes as finger DOF (fist, flat, index point, ...);
* :mod:`.ik` -- placing a named sensitive point at a world target with the arm IK;
* :mod:`.keyframes` -- keyframe specifications, solving them on Joe and smooth interpolation;
* :mod:`.signs` -- the words of the bundled library, written as keyframes;
* :mod:`.raw` -- simulated "raw capture" versions (glove and tracker noise, drift, drops);
* :mod:`.build_library` -- ``python -m core.authoring.build_library`` regenerates
  ``resources/library/`` deterministically.
"""
