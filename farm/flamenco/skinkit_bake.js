// SPDX-License-Identifier: GPL-3.0-or-later
// Flamenco 3 job type "SkinKit Bake" (written for Flamenco 3.8): a SkinKit
// bake split into frame chunks baked in parallel on the workers, then merged
// into one cache per object. docs/farm.md has the whole story.
//
// Install: copy this file into the "scripts" folder next to the Flamenco
// Manager executable (create it, then restart the Manager once).
// Workers need a SkinKit checkout built with scripts/setup.sh, at the path the
// Manager's two-way variable "skinkit" gives for their platform (or the
// "SkinKit folder" setting), and shared storage for the shot and the caches.
// Every task runs the Manager's {blender} with {blenderArgs}, so a Linux,
// Windows or macOS worker runs the same job.

const JOB_TYPE = {
  label: "SkinKit Bake",
  description: "Bake skinned meshes to PC2/MDD point caches in frame chunks, then merge them",
  settings: [
    // Shown in Blender's Flamenco panel (eval: the add-on fills them in from the scene).
    { key: "objects", type: "string", required: true,
      eval: "','.join(o.name for o in C.selected_objects if o.type == 'MESH')",
      evalInfo: { showLinkButton: true, description: "The selected meshes" },
      description: "Comma-separated names of the meshes to bake" },
    { key: "frames", type: "string", required: true,
      eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
      evalInfo: { showLinkButton: true, description: "The scene's frame range" },
      description: "Frame range to bake, A-B" },
    { key: "chunks", type: "int32", required: true, default: 4, propargs: { min: 1, max: 1000 },
      description: "Number of bake tasks the frames are split into (at most one per frame)" },
    { key: "method", type: "string", required: true, default: "OBJECT",
      choices: ["OBJECT", "LBS", "DQS", "BLEND", "COR"],
      description: "Skinning method; OBJECT: each object's own SkinKit setting" },
    { key: "format", type: "string", required: true, default: "pc2", choices: ["pc2", "mdd"],
      description: "Point cache format (both load in Blender's Mesh Cache modifier)" },
    { key: "subdivide", type: "int32", required: true, default: 0, propargs: { min: 0, max: 6 },
      description: "OpenSubdiv (Catmull-Clark) levels applied to the skinned cage; 0: none" },
    { key: "output_dir", type: "string", subtype: "dir_path", required: true,
      eval: "str(abspath('//caches'))",
      evalInfo: { showLinkButton: true, description: "caches/ next to the .blend file" },
      description: "Folder for the caches, on shared storage; each is <blend>_<object>.<format>" },
    { key: "skinkit", type: "string", subtype: "dir_path", required: true, default: "{skinkit}",
      description: "SkinKit checkout on the workers; {skinkit}: the Manager's variable of that name" },
    // Filled in by the add-on on submission (the saved or packed .blend file).
    { key: "blendfile", type: "string", required: true, visible: "web",
      description: "The shot (.blend) on shared storage" },
  ],
};

// What bpy.path.clean_name makes of an object name in the cache's file name:
// every character up to U+00FE but A-Z a-z 0-9 _ - becomes "_".
function cleanName(name) {
  return name.replace(/[\u0000-\u00fe]/g, (c) => (/[A-Za-z0-9_-]/.test(c) ? c : "_"));
}

function frameRange(frames) {
  const m = /^\s*(\d+)\s*(?:-|\.\.)\s*(\d+)\s*$/.exec(frames);
  if (!m) throw `frames: expected a range A-B, got "${frames}"`;
  const a = parseInt(m[1], 10);
  const b = parseInt(m[2], 10);
  if (b < a) throw `frames: the range ${frames} ends before it starts`;
  return [a, b];
}

function blenderCommand(blendfile, script, scriptArgs) {
  return author.Command("blender-render", {
    exe: "{blender}",
    exeArgs: "{blenderArgs}",
    argsBefore: ["-b", "--factory-startup", "-noaudio"],
    blendfile: blendfile,
    args: ["--python-exit-code", "3", "--python", script, "--"].concat(scriptArgs),
  });
}

// A job submitted by command may leave out the settings that have a
// default; a choice outside its list or a missing required setting is refused
// (the Manager answers the submission with the message).
function checkSettings(s) {
  for (const setting of JOB_TYPE.settings) {
    const value = s[setting.key];
    if (value === undefined || value === null || value === "") {
      if ("default" in setting) s[setting.key] = setting.default;
      else if (setting.required) throw `${setting.key}: this setting is required`;
    } else if (setting.choices && setting.choices.indexOf(value) < 0) {
      throw `${setting.key}: one of ${setting.choices.join(", ")}, not "${value}"`;
    }
  }
}

function compileJob(job) {
  const s = job.settings;
  checkSettings(s);
  const objects = s.objects.split(",").map((o) => o.trim()).filter((o) => o.length > 0);
  if (objects.length == 0) throw "objects: give at least one mesh";
  const files = {};
  for (const o of objects) {
    const file = cleanName(o);
    if (file in files) throw `objects: "${files[file]}" and "${o}" would both be cached as ${file}`;
    files[file] = o;
  }
  const [first, last] = frameRange(s.frames);
  const chunks = Math.min(Math.max(1, Math.floor(s.chunks)), last - first + 1);
  const format = s.format;
  const script = path.join(s.skinkit, "scripts", "skinkit_bake.py");
  const args = ["--frames", `${first}-${last}`, "--format", format,
                "--out", path.join(s.output_dir, `{blend}_{object}.${format}`)];
  for (const o of objects) args.push("--object", o);
  if (s.method && s.method != "OBJECT") args.push("--method", s.method);
  if (s.subdivide > 0) args.push("--subdivide", String(s.subdivide));

  const bakes = [];
  for (let i = 1; i <= chunks; i++) {
    const task = author.Task(`bake-chunk-${i}-of-${chunks}`, "blender");
    task.addCommand(blenderCommand(s.blendfile, script, args.concat(["--chunk", `${i}/${chunks}`])));
    job.addTask(task);
    bakes.push(task);
  }
  const blend = path.stem(s.blendfile);
  const merges = [];
  for (const o of objects) {
    merges.push("--merge", path.join(s.output_dir, `${blend}_${cleanName(o)}.${format}`));
  }
  const merge = author.Task("merge", "blender");
  // The shot is opened for its frame rate (MDD stores times).
  merge.addCommand(blenderCommand(s.blendfile, script, merges));
  for (const t of bakes) merge.addDependency(t);
  job.addTask(merge);
}
