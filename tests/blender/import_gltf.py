"""Imports a glTF binary into an empty Blender scene (headless) and prints what came in as one
JSON line after RESULT: objects, actions and each action's frame range at the scene's rate.

Usage: blender -b --factory-startup --python import_gltf.py -- FILE.glb
"""
import json
import sys

# Debian 12's Blender 3.4 glTF importer uses numpy.bool, an alias numpy 1.24 dropped.
import numpy

numpy.bool = bool

import bpy  # noqa: E402

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
scene = bpy.context.scene
print(
    "RESULT "
    + json.dumps(
        {
            "fps": scene.render.fps / scene.render.fps_base,
            "objects": sorted(o.name for o in bpy.data.objects),
            "actions": len(bpy.data.actions),
            "ranges": [list(a.frame_range) for a in bpy.data.actions],
        }
    )
)
