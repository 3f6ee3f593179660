# SPDX-License-Identifier: GPL-3.0-or-later
"""Submits a SkinKit Bake job the way Flamenco's own Blender add-on does, with
the add-on the Manager serves: fetch the Manager's job types, pick SkinKit
Bake (the add-on builds its settings panel and evaluates the visible `eval`
settings), select the meshes, then the Submit operator's steps: the job from
the scene, the eval-on-submit settings evaluated, the .blend path set, a
check with the Manager, the submission. Only the operator's saving of the
.blend is left out (it would resave the shot in this Blender's version).

usage (Blender as a module, tests/blender/bpy_runner.py, add-on in
BLENDER_USER_SCRIPTS): bpy_runner.py --file SHOT.blend submit_with_addon.py --
MANAGER_URL JOB_NAME CHUNKS OBJECT [OBJECT ...]
Prints the panel's settings as JSON and "submitted job ID"."""

import json
import os
import sys

import addon_utils
import bpy

url, name, chunks = sys.argv[sys.argv.index("--") + 1:][:3]
meshes = sys.argv[sys.argv.index("--") + 4:]
if addon_utils.enable("flamenco", default_set=True) is None:
    sys.exit("could not enable the Flamenco add-on")
from flamenco import comms, job_submission, job_types  # noqa: E402  (the add-on's modules)

context = bpy.context
scene = context.scene
context.preferences.addons["flamenco"].preferences.manager_url = url
api_client = comms.flamenco_api_client(url)
report, level = comms.ping_manager(context.window_manager, scene, api_client)
assert level == "INFO", report
for o in context.view_layer.objects:
    o.select_set(o.name in meshes)
scene.flamenco_job_name = name
scene.flamenco_job_type = "skinkit-bake"  # the add-on makes the settings and evaluates them
settings = scene.flamenco_job_settings
shown = {k: getattr(settings, k) for k in ("objects", "frames", "output_dir", "skinkit",
                                           "method", "format", "chunks", "subdivide")}
print("panel settings: %s" % json.dumps(shown))
# The artist's edit in the panel.
settings.chunks = int(chunks)

job = job_submission.job_for_scene(scene)
settings.eval_hidden_settings_of_job(context, job)
job_submission.set_blend_file(settings.job_type, job, bpy.data.filepath)
job_submission.submit_job_check(job, api_client)
submitted = job_submission.submit_job(job, api_client)
print("submitted job %s" % submitted.id)
api_client.close()
# With the Flamenco add-on enabled, Blender as a module (seen with 4.5) never
# finishes exiting, even with the add-on disabled again: end here.
sys.stdout.flush()
sys.stderr.flush()
os._exit(0)
