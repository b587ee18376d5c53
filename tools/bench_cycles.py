"""Blender Cycles peer of the benchmark: `blender -b --factory-startup -P bench_cycles.py -- JOB`.

JOB (written by tools/bench_peers.py) names our scene JSON, the resolution, the spp values and
the output pattern. The scene is built from scratch: the VDB as a volume object (OpenVDB import,
moved by -0.5 voxel to match OpenVDB's voxel-centre convention, see build()),
a material sigma_s * density -> Volume Scatter (white, anisotropy g) plus sigma_a * density ->
Volume Absorption (black, so its coefficient is its density), a sun (strength = irradiance W/m²,
angle 0, pointing along our direction of travel), point lights (radius 0, power 4π × intensity:
Cycles gives a point light of P watts the intensity P / 4π W/sr), spot lights as such point lights
whose emission is our smoothstep falloff built from light-shader nodes (see spot_nodes(); Cycles'
own spot multiplies by cos θ and blends differently), the world background (environment
radiance), the camera with a vertical field of view. Cycles CPU, no denoising, no adaptive
sampling, no clamping, 1024 volume bounces, a 0.01-pixel filter (close to our box), Standard view
(the EXR is scene linear either way). Prints BENCH_TIMES and BENCH_CPU {"spp": seconds}: wall and process CPU time of each render call.
"""
import json
import math
import os
import sys
import time

import bpy
import mathutils

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_peers import rgb3, spot_cosines, unit  # noqa: E402


def point_light(sc, name, l):
    """A Cycles point light of radius 0 with our intensity (W/sr) at our position."""
    I = rgb3(l.get("intensity", 1.0))
    peak = max(I) or 1.0
    lamp = bpy.data.lights.new(name, "POINT")
    lamp.energy = 4.0 * math.pi * peak
    lamp.color = (I[0] / peak, I[1] / peak, I[2] / peak)
    lamp.shadow_soft_size = 0.0
    obj = bpy.data.objects.new(name, lamp)
    obj.location = l.get("position", [0, 0, 0])
    sc.collection.objects.link(obj)
    return lamp


def spot_nodes(lamp, l):
    """Our spot's angular factor on a point light: smoothstep((c - cos_end) / (cos_start -
    cos_end)) of c = the cosine between the emitted direction and the axis (src/lights/
    spot_light.cpp). In a light shader, Geometry > Incoming is the direction from the light to
    the point being lit (world space)."""
    cos_end, cos_start = spot_cosines(l)
    axis = unit(l.get("direction", [0, -1, 0]))
    lamp.use_nodes = True
    nt = lamp.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)

    def math_node(op, a, b, clamp=False):
        m = nt.nodes.new("ShaderNodeMath")
        m.operation = op
        m.use_clamp = clamp
        for k, x in enumerate((a, b)):
            if isinstance(x, float):
                m.inputs[k].default_value = x
            else:
                nt.links.new(x, m.inputs[k])
        return m.outputs[0]

    geo = nt.nodes.new("ShaderNodeNewGeometry")
    dot = nt.nodes.new("ShaderNodeVectorMath")
    dot.operation = "DOT_PRODUCT"
    nt.links.new(geo.outputs["Incoming"], dot.inputs[0])
    dot.inputs[1].default_value = axis
    c = dot.outputs["Value"]
    if cos_start > cos_end:
        t = math_node("MULTIPLY", math_node("SUBTRACT", c, cos_end), 1.0 / (cos_start - cos_end),
                      clamp=True)
        # t² (3 − 2t)
        f = math_node("MULTIPLY", math_node("MULTIPLY", t, t),
                      math_node("SUBTRACT", 3.0, math_node("MULTIPLY", t, 2.0)))
    else:  # a hard edge
        f = math_node("GREATER_THAN", c, cos_end)
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (1, 1, 1, 1)
    nt.links.new(f, em.inputs["Strength"])
    out = nt.nodes.new("ShaderNodeOutputLight")
    nt.links.new(em.outputs[0], out.inputs["Surface"])


def build(job):
    with open(job["scene"]) as f:
        s = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    cy = sc.cycles
    cy.device = "CPU"
    cy.use_denoising = False
    cy.use_adaptive_sampling = False
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.light_sampling_threshold = 0.0
    cy.max_bounces = 1024
    cy.volume_bounces = 1024
    cy.diffuse_bounces = cy.glossy_bounces = cy.transmission_bounces = 0
    cy.transparent_max_bounces = 1024
    # Cycles ray-marches heterogeneous volumes with steps of this many voxels (its default 1);
    # VDBP_CYCLES_STEP_RATE overrides it to measure the bias that step leaves in dense media.
    cy.volume_step_rate = float(os.environ.get("VDBP_CYCLES_STEP_RATE", "1.0"))
    cy.volume_max_steps = 1024
    cy.filter_width = 0.01
    cy.seed = 1
    sc.render.threads_mode = "FIXED"
    sc.render.threads = job["threads"]
    sc.render.resolution_x, sc.render.resolution_y = job["res"]
    sc.render.resolution_percentage = 100
    sc.render.film_transparent = False
    sc.view_settings.view_transform = "Standard"
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.render.image_settings.exr_codec = "ZIP"

    # Camera: Blender's looks down its local -Z with +Y up.
    c = s["camera"]
    cam = bpy.data.cameras.new("cam")
    cam.sensor_fit = "VERTICAL"
    cam.angle_y = math.radians(c.get("fov", 40))
    cam.clip_start, cam.clip_end = 1e-3, 1e6
    pos = mathutils.Vector(c.get("position", [0, 0, 5]))
    look = mathutils.Vector(c.get("look_at", [0, 0, 0]))
    fwd = (look - pos).normalized()
    right = fwd.cross(mathutils.Vector(c.get("up", [0, 1, 0]))).normalized()
    up = right.cross(fwd)
    m = mathutils.Matrix.Identity(4)
    for i in range(3):
        m[i][0], m[i][1], m[i][2], m[i][3] = right[i], up[i], -fwd[i], pos[i]
    cam_obj = bpy.data.objects.new("cam", cam)
    cam_obj.matrix_world = m
    sc.collection.objects.link(cam_obj)
    sc.camera = cam_obj

    # The volume and its material.
    v = s["volumes"][0]
    vdb = os.path.join(os.path.dirname(job["scene"]), v["file"])
    vol = bpy.data.volumes.new("vol")
    vol.filepath = vdb
    # Cycles stores grids as NanoVDB in half floats by default; full precision, as we read them.
    vol.render.precision = "FULL"
    vol_obj = bpy.data.objects.new("vol", vol)
    # Blender puts a VDB half a voxel off OpenVDB's convention (voxel values at integer index
    # coordinates, which we and Mitsuba's .vol follow): measured on the Mantaflow smoke at 256
    # spp, relMSE 9.9e-4 as loaded, 3.3e-4 moved by -0.5 voxel (noise alone 4.8e-4), 2.4e-3 moved
    # by +0.5. So the object is moved by -0.5 voxel along each index axis.
    vol.grids.load()
    grid = vol.grids.get(v.get("density_grid", "density"))
    if grid is None:
        raise SystemExit("bench_cycles: %s: Blender finds no grid %s" %
                         (vdb, v.get("density_grid", "density")))
    axes = grid.matrix_object.to_3x3()
    vol_obj.location = -0.5 * (axes @ mathutils.Vector((1.0, 1.0, 1.0)))
    # Diagnostics: VDBP_CYCLES_OFFSET="dx,dy,dz" moves the volume by that instead (world units).
    if os.environ.get("VDBP_CYCLES_OFFSET"):
        vol_obj.location = [float(c) for c in os.environ["VDBP_CYCLES_OFFSET"].split(",")]
    sc.collection.objects.link(vol_obj)
    mat = bpy.data.materials.new("medium")
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    attr = nt.nodes.new("ShaderNodeAttribute")
    attr.attribute_type = "GEOMETRY"
    attr.attribute_name = v.get("density_grid", "density")
    scale = float(v.get("density_scale", 1.0))

    def scaled(k):
        mul = nt.nodes.new("ShaderNodeMath")
        mul.operation = "MULTIPLY"
        nt.links.new(attr.outputs["Fac"], mul.inputs[0])
        mul.inputs[1].default_value = k * scale
        return mul.outputs[0]

    scat = nt.nodes.new("ShaderNodeVolumeScatter")
    scat.inputs["Color"].default_value = (1, 1, 1, 1)
    scat.inputs["Anisotropy"].default_value = float(v.get("phase_g", 0.0))
    nt.links.new(scaled(float(v.get("sigma_s", 1.0))), scat.inputs["Density"])
    absn = nt.nodes.new("ShaderNodeVolumeAbsorption")
    absn.inputs["Color"].default_value = (0, 0, 0, 1)
    nt.links.new(scaled(float(v.get("sigma_a", 0.0))), absn.inputs["Density"])
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(scat.outputs[0], add.inputs[0])
    nt.links.new(absn.outputs[0], add.inputs[1])
    outn = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(add.outputs[0], outn.inputs["Volume"])
    vol.materials.append(mat)

    # Lights.
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (0, 0, 0, 1)
    bg.inputs["Strength"].default_value = 1.0
    sc.world = world
    for i, l in enumerate(s.get("lights", [])):
        if l["type"] == "point":
            point_light(sc, "point%d" % i, l)
        elif l["type"] == "spot":
            spot_nodes(point_light(sc, "spot%d" % i, l), l)
        elif l["type"] == "environment":
            rad = rgb3(l.get("radiance", 1.0))
            bg.inputs["Color"].default_value = (rad[0], rad[1], rad[2], 1)
            if not l.get("visible", True):
                raise SystemExit("bench_cycles: an invisible environment is not translated")
        elif l["type"] == "directional":
            irr = rgb3(l.get("irradiance", 1.0))
            peak = max(irr) or 1.0
            sun = bpy.data.lights.new("sun", "SUN")
            sun.energy = peak
            sun.color = (irr[0] / peak, irr[1] / peak, irr[2] / peak)
            sun.angle = 0.0
            sun_obj = bpy.data.objects.new("sun", sun)
            d = mathutils.Vector(l.get("direction", [0, -1, 0])).normalized()
            sun_obj.rotation_mode = "QUATERNION"
            sun_obj.rotation_quaternion = d.to_track_quat("-Z", "Y")
            sc.collection.objects.link(sun_obj)
        else:
            raise SystemExit("bench_cycles: light type %s is not translated" % l["type"])
    return sc


def main():
    job_path = sys.argv[sys.argv.index("--") + 1]
    with open(job_path) as f:
        job = json.load(f)
    sc = build(job)
    times, cpus = {}, {}
    for i, spp in enumerate([1] + job["spps"]):
        sc.cycles.samples = spp
        sc.render.filepath = job["out"] % spp
        t0, c0 = time.perf_counter(), time.process_time()
        bpy.ops.render.render(write_still=True)
        if i > 0:  # the first render is the warm-up
            times[str(spp)] = time.perf_counter() - t0
            cpus[str(spp)] = time.process_time() - c0
            if cpus[str(spp)] > job.get("budget_cpu_s", 1e30):  # the next would take too long
                break
    print("BENCH_TIMES " + json.dumps(times), flush=True)
    print("BENCH_CPU " + json.dumps(cpus), flush=True)


main()
