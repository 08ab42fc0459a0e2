"""Run inside Blender (``blender -b --python THIS -- IN.glb OUT.json FPS BONE[,BONE...]``):
import IN.glb with Blender's own glTF importer and write, per frame of its animation, the
world positions of the named bones' heads (glTF axes: Blender's Z-up turned back to Y-up)."""

import json
import os
import sys

# Blender's glTF importer needs numpy; Debian's Blender runs the system Python, which may
# lack it: the test passes the folder holding the test environment's numpy
if os.environ.get("SIGNRETARGET_NUMPY_DIR"):
    sys.path.append(os.environ["SIGNRETARGET_NUMPY_DIR"])

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
src, out, fps, bones = argv[0], argv[1], float(argv[2]), argv[3].split(",")
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = int(round(fps))
scene.render.fps_base = scene.render.fps / fps
bpy.ops.import_scene.gltf(filepath=src)
arm = next(o for o in scene.objects if o.type == "ARMATURE")
act = arm.animation_data.action if arm.animation_data else None
f0, f1 = (int(round(v)) for v in act.frame_range) if act else (0, 0)
rows = []
for f in range(f0, f1 + 1):
    scene.frame_set(f)
    row = {}
    for b in bones:
        pb = arm.pose.bones.get(b)
        if pb is None:
            continue
        p = arm.matrix_world @ pb.head
        row[b] = [p.x, p.z, -p.y]            # Blender (x, -z, y) <- glTF (x, y, z)
    rows.append(row)
with open(out, "w") as fh:
    json.dump({"first_frame": f0, "frames": rows, "action": act.name if act else None}, fh)
