"""Third-party skeletons: name tables of conventions, structural mapping, axes and units,
root motion and output on the user's own rig (see ``docs/bvh.md``).

* :mod:`.names` -- joint-name normalisation (namespaces, prefixes, side markers);
* :mod:`.conventions` -- the name tables (``conventions/*.json``) and matching;
* :mod:`.structure` -- mapping from the tree alone;
* :mod:`.axes` -- up/forward axes and units from the rest pose;
* :mod:`.model` -- :class:`ImportSkeleton`, the import model of any BVH hierarchy;
* :mod:`.align` -- rest alignment of its bones onto ours;
* :mod:`.character` -- a character from its rest pose;
* :mod:`.solve` -- our DOF from its world motion;
* :mod:`.describe` -- what ``signretarget info`` says about it;
* :mod:`.rest` -- what the rest pose is (T/A/arms down, palms);
* :mod:`.root` -- root motion (``Clip.root``);
* :mod:`.rig` -- writing a clip on a rig's own skeleton.
"""
