"""Run inside Blender (``blender -b --python tests/blender_stand.py -- JOBS.json OUT.json``):
import each BVH with Blender's own importer and report, per frame, the lowest point of the
figure (bone heads and the tails of leaf bones: the End Sites) and the hips height, in
metres on Blender's up axis (Z).

JOBS.json: [{"path": ..., "scale": metres per file unit, "up": "Y" | "-Y" | "Z" | ...,
"forward": ..., "hips": joint name}]; the lowest point is taken over the hips and the bones
below them (a ground bone above the hips is not a foot); ``"no_tail"``: bones whose End
Site has zero length (Blender gives them an invented tail, not a point of the file).  Debian's Blender 3.4 on Python 3.11 opens BVH files
with mode "rU", which Python 3.11 refuses: the mode is patched here, in this Blender
session only (never in the product)."""

import builtins
import json
import sys

import bpy

_open = builtins.open


def _open_without_U(file, mode="r", *args, **kwargs):
    if isinstance(mode, str) and "U" in mode:
        mode = mode.replace("U", "") or "r"
    return _open(file, mode, *args, **kwargs)


builtins.open = _open_without_U


def measure(job):
    before = set(bpy.data.objects)
    bpy.ops.import_anim.bvh(filepath=job["path"], global_scale=job["scale"], frame_start=1,
                            use_fps_scale=False, update_scene_fps=False,
                            update_scene_duration=True, rotate_mode="NATIVE",
                            axis_forward=job["forward"], axis_up=job["up"])
    arm = next(o for o in bpy.data.objects if o not in before and o.type == "ARMATURE")
    scene = bpy.context.scene
    act = arm.animation_data.action if arm.animation_data else None
    first, last = (int(act.frame_range[0]), int(act.frame_range[1])) if act else (1, 1)
    hips_bone = arm.pose.bones[job["hips"]]
    body = [b for b in arm.pose.bones if b == hips_bone or hips_bone in b.parent_recursive]
    leaves = [b for b in body if not b.children and b.name not in set(job.get("no_tail", ()))]
    low, hips = [], []
    for f in range(first, last + 1):
        scene.frame_set(f)
        M = arm.matrix_world
        zs = [(M @ b.head).z for b in body] + [(M @ b.tail).z for b in leaves]
        low.append(min(zs))
        hips.append((M @ arm.pose.bones[job["hips"]].head).z)
    for o in list(bpy.data.objects):
        if o not in before:
            bpy.data.objects.remove(o, do_unlink=True)
    return {"path": job["path"], "frames": len(low), "lowest": low, "hips": hips}


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    jobs = json.load(_open(argv[0]))
    out = []
    for job in jobs:
        try:
            out.append(measure(job))
        except Exception as e:  # noqa: BLE001 -- reported to the test, which fails on it
            out.append({"path": job["path"], "error": f"{type(e).__name__}: {e}"})
    with _open(argv[1], "w") as fh:
        json.dump(out, fh)


main()
