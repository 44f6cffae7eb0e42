# Draws one frame of a glTF motion with Blender's own glTF importer and renderer, for the README's
# picture beside `t2m render`, and checks the import: the head of every bone named as an SMPL joint,
# on every frame, against the joints `t2m motion convert FILE.glb joints.npy` reads (max distance).
#   blender -b --factory-startup -P tools/render_gltf_blender.py -- IN.glb OUT.png FRAME [JOINTS.npy|-] [WxH] [BESIDE.png]
# With BESIDE.png (a frame of `t2m render --frames`, same size), OUT.png is Blender's frame on the
# left and that one on the right. OUT "-": only the check, no render (no display needed).
# Camera as t2m render's three-quarter view (yaw 0.55, pitch 0.32 rad, 0.6 rad vertical field of
# view) following the pelvis; glTF's +Y up is Blender's +Z (the importer converts).
import math
import sys

import bpy
import mathutils
import numpy

# Blender 3.4's importer (Debian bookworm) still says numpy.bool, which numpy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

argv = sys.argv[sys.argv.index("--") + 1:]
glb, out, frame = argv[0], argv[1], int(argv[2])
joints_npy = argv[3] if len(argv) > 3 and argv[3] != "-" else None
w, h = (int(v) for v in (argv[4] if len(argv) > 4 else "480x480").split("x"))
beside = argv[5] if len(argv) > 5 else None

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 20  # the file's key rate, so glTF key k is Blender frame k
bpy.ops.import_scene.gltf(filepath=glb)
arm = next(o for o in scene.objects if o.type == "ARMATURE")
act = arm.animation_data.action
first = int(round(act.frame_range[0]))
print("t2m: action frames", act.frame_range[0], "..", act.frame_range[1])

names = ["pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
         "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
         "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist"]


def joints_at(f):
    scene.frame_set(f)
    # Blender Z-up back to glTF Y-up: (x, y, z) -> (x, z, -y).
    out = []
    for n in names:
        p = arm.matrix_world @ arm.pose.bones[n].head
        out.append((p.x, p.z, -p.y))
    return out


if joints_npy:
    import numpy as np
    ref = np.load(joints_npy)
    worst = 0.0
    for k in range(ref.shape[0]):
        got = np.array(joints_at(first + k))
        worst = max(worst, float(np.abs(np.linalg.norm(got - ref[k], axis=1)).max()))
    print("t2m: Blender import vs t2m joints: %d frames, max %.3g m" % (ref.shape[0], worst))

if out == "-":
    sys.exit(0)
scene.frame_set(first + frame)
pelvis = arm.matrix_world @ arm.pose.bones["pelvis"].head
yaw, pitch, fov, dist = 0.55, 0.32, 0.6, 3.5
# t2m render's eye direction in glTF axes, then to Blender's.
d = mathutils.Vector((math.sin(yaw) * math.cos(pitch), math.sin(pitch), math.cos(yaw) * math.cos(pitch)))
d = mathutils.Vector((d.x, -d.z, d.y))
target = mathutils.Vector((pelvis.x, pelvis.y, 0.85))
cam_data = bpy.data.cameras.new("cam")
cam_data.angle_y = fov
cam_data.sensor_fit = "VERTICAL"
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
cam.location = target + d * dist
cam.rotation_euler = (-d).to_track_quat("-Z", "Y").to_euler()
scene.camera = cam
bpy.ops.mesh.primitive_plane_add(size=400, location=(pelvis.x, pelvis.y, 0))
floor = bpy.context.active_object
mat = bpy.data.materials.new("floor")
mat.diffuse_color = (1.0, 1.0, 1.0, 1)
floor.data.materials.append(mat)
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.data.energy = 3.0
sun.rotation_euler = (math.radians(35), 0, math.radians(30))
scene.collection.objects.link(sun)
world = bpy.data.worlds.new("world")
world.color = (1, 1, 1)
scene.world = world
scene.render.engine = "BLENDER_WORKBENCH"
shading = scene.display.shading
shading.light = "STUDIO"
shading.color_type = "MATERIAL"
shading.show_shadows = True
shading.show_cavity = False
scene.display.shadow_focus = 0.2
scene.render.resolution_x, scene.render.resolution_y = w, h
scene.render.film_transparent = False
scene.view_settings.view_transform = "Standard"
scene.render.filepath = out
bpy.ops.render.render(write_still=True)
if beside:
    left = bpy.data.images.load(out)
    right = bpy.data.images.load(beside)
    assert tuple(left.size) == tuple(right.size), "BESIDE must be %dx%d" % tuple(left.size)
    a = numpy.array(left.pixels[:]).reshape(h, w, 4)
    b = numpy.array(right.pixels[:]).reshape(h, w, 4)
    gap = numpy.ones((h, 8, 4))
    both = numpy.concatenate([a, gap, b], axis=1)
    img = bpy.data.images.new("both", width=2 * w + 8, height=h, alpha=False)
    img.pixels = both.ravel().tolist()
    img.filepath_raw = out
    img.file_format = "PNG"
    img.save()
print("t2m: wrote", out)
