"""Run inside Blender: import a GLB with Blender's own glTF importer and report what it made.

    blender -b --factory-startup --python blender_gltf_probe.py -- IN.glb OUT.json FPS 0,10,...

Writes JSON: the armature's bone names, each action's name and frame range, and for every
action the world head position of every bone at the sampled frames, converted back from
Blender's Z-up to glTF's Y-up (x, z, -y), in metres. Frames are glTF key indices (0 = the
first key); the importer's own frame offset is read from the action, not assumed.
"""

import json
import sys

import bpy
import numpy

# Debian's Blender 3.4 importer still writes np.bool, an alias numpy 1.24 removed (its
# set_poly_smoothing fails on any mesh with normals): give the alias back before importing.
if "bool" not in vars(numpy):
    numpy.bool = bool

args = sys.argv[sys.argv.index("--") + 1 :]
glb, out, fps, sampled = args[0], args[1], float(args[2]), [int(f) for f in args[3].split(",")]

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
# The importer keys frame time * scene.render.fps (fps_base plays no part): a 30.00003 fps
# take's last key lands a hair before its frame number, which the test rounds.
scene.render.fps = round(fps)
bpy.ops.import_scene.gltf(filepath=glb)

armature = next(o for o in scene.objects if o.type == "ARMATURE")
report = {
    "blender": bpy.app.version_string,
    "bones": [b.name for b in armature.data.bones],
    "actions": [],
}
for action in sorted(bpy.data.actions, key=lambda a: a.name):
    armature.animation_data.action = action
    first, last = (float(x) for x in action.frame_range)
    keys = sorted({round(k.co[0], 3) for fc in action.fcurves for k in fc.keyframe_points})
    positions = {}
    for f in sampled:
        scene.frame_set(round(first) + f)
        world = armature.matrix_world
        positions[str(f)] = {
            pb.name: [(world @ pb.head)[0], (world @ pb.head)[2], -(world @ pb.head)[1]]
            for pb in armature.pose.bones
        }
    report["actions"].append(
        {
            "name": action.name,
            "frame_range": [first, last],
            "key_frames": len(keys),
            "positions": positions,
        }
    )
with open(out, "w") as fh:
    json.dump(report, fh)
