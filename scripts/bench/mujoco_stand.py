"""MuJoCo stepping the Menagerie A1 (robots/reference/unitree_a1/scene.xml) standing under its
own position servos: wall time per simulated second, for comparison with sim_plant."""
import sys
import time

import mujoco

scene = sys.argv[1]
# The reference copy ships without its visual meshes: drop the mesh geoms (visual only, no
# contact), the mesh assets and the textures. Collision geoms and inertias are untouched.
spec = mujoco.MjSpec.from_file(scene)
for geom in [g for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH]:
    spec.delete(geom)
for mesh in list(spec.meshes):
    spec.delete(mesh)
for texture in list(spec.textures):
    spec.delete(texture)
for material in spec.materials:
    material.textures = [""] * len(material.textures)
model = spec.compile()
data = mujoco.MjData(model)
mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
data.ctrl[:] = data.qpos[7:]
sim_seconds = 10.0
steps = int(sim_seconds / model.opt.timestep)
runs = []
for _ in range(5):
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.ctrl[:] = data.qpos[7:]
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    runs.append((time.perf_counter() - start) / sim_seconds)
    assert data.qpos[2] > 0.2, "the robot fell"
runs.sort()
print(f"mujoco {mujoco.__version__} A1 stand, {model.opt.timestep * 1e3:.1f} ms step: median {runs[2] * 1e3:.2f} ms wall "
      f"per simulated s (best {runs[0] * 1e3:.2f} ms), {runs[2] / steps * sim_seconds * 1e6:.1f} us per step")
