// SPDX-License-Identifier: GPL-3.0-or-later
// Flamenco 3 job type: a SkinKit bake split into frame chunks baked in
// parallel on the workers, then merged into one cache per object.
// Install: copy this file into the "scripts" folder next to the Flamenco
// Manager executable and restart the Manager (see the README, "Farm").
// Workers need a checkout of SkinKit (built once with scripts/setup.sh) at
// the path given in "SkinKit folder", and shared storage for the .blend file
// and the output.

const JOB_TYPE = {
  label: "SkinKit Bake",
  description: "Bake bound meshes to PC2/MDD point caches in frame chunks, then merge",
  settings: [
    { key: "blendfile", type: "string", subtype: "file_path", required: true,
      description: "The shot (.blend) on shared storage" },
    { key: "objects", type: "string", required: true,
      description: "Comma-separated mesh object names (plain names: letters, digits, _ .)" },
    { key: "frames", type: "string", required: true,
      eval: "f'{C.scene.frame_start}-{C.scene.frame_end}'",
      description: "Frame range A-B" },
    { key: "chunks", type: "int32", default: 4, description: "Number of chunks (tasks)" },
    { key: "method", type: "string", default: "",
      description: "LBS, DQS, BLEND or COR; empty: each object's own" },
    { key: "format", type: "string", default: "pc2", choices: ["pc2", "mdd"] },
    { key: "subdivide", type: "int32", default: 0, description: "OpenSubdiv levels (0: none)" },
    { key: "output_dir", type: "string", subtype: "dir_path", required: true,
      description: "Folder for the caches (shared storage)" },
    { key: "skinkit", type: "string", subtype: "dir_path", required: true,
      description: "SkinKit folder on the workers" },
  ],
};

function compileJob(job) {
  const s = job.settings;
  const wrapper = path.join(s.skinkit, "scripts", "skinkit-bake");
  const objects = s.objects.split(",").map((o) => o.trim()).filter((o) => o.length > 0);
  if (objects.length == 0) throw "objects: give at least one mesh";
  const chunks = Math.max(1, s.chunks);
  const out = path.join(s.output_dir, "{blend}_{object}.{ext}");
  const common = ["--frames", s.frames, "--format", s.format, "--out", out];
  for (const o of objects) common.push("--object", o);
  if (s.method) common.push("--method", s.method);
  if (s.subdivide > 0) common.push("--subdivide", String(s.subdivide));

  const bakes = [];
  for (let i = 1; i <= chunks; i++) {
    const task = author.Task(`bake-chunk-${i}-of-${chunks}`, "misc");
    task.addCommand(author.Command("exec", {
      exe: wrapper,
      args: [s.blendfile].concat(common, ["--chunk", `${i}/${chunks}`]),
    }));
    job.addTask(task);
    bakes.push(task);
  }
  const blend = path.stem(s.blendfile);
  const merge = author.Task("merge", "misc");
  for (const o of objects) {
    merge.addCommand(author.Command("exec", {
      exe: wrapper,
      args: ["--merge", path.join(s.output_dir, `${blend}_${o}.${s.format}`)],
    }));
  }
  for (const t of bakes) merge.addDependency(t);
  job.addTask(merge);
}
