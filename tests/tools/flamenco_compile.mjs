// Runs a Flamenco 3 job type's compileJob() the way Flamenco Manager does, with stand-ins for the
// globals Manager gives job-type scripts (author.Task, author.Command, job.addTask, task.addCommand,
// frameChunker, print, alert, formatTimestampLocal), and prints what it authored as JSON:
//   node flamenco_compile.mjs JOB_TYPE.js JOB.json
// frameChunker follows Flamenco's documented behaviour: frames sorted and deduplicated ("A-B" or
// "A..B" ranges, comma lists), cut into chunks of at most chunkSize frames, each chunk written back
// with consecutive runs of three or more frames as "A-B" and others as single frames ("1,2", "3-5").
import fs from "node:fs";
import vm from "node:vm";

function explode(frames) {
    const set = new Set();
    for (const part of String(frames).replaceAll("..", "-").split(",")) {
        const ends = part.split("-").map((text) => {
            if (!/^\s*-?\d+\s*$/.test(text)) throw new Error(`invalid range "${frames}": ${part}`);
            return parseInt(text, 10);
        });
        if (ends.length > 2) throw new Error(`invalid range "${frames}": ${part}`);
        for (let frame = ends[0]; frame <= ends[ends.length - 1]; frame++) set.add(frame);
    }
    return [...set].sort((a, b) => a - b);
}

function merge(frames) {
    const out = [];
    let start = frames[0];
    for (let i = 1; i <= frames.length; i++) {
        if (i < frames.length && frames[i] === frames[i - 1] + 1) continue;
        const end = frames[i - 1];
        if (end - start >= 2) out.push(`${start}-${end}`);
        else for (let f = start; f <= end; f++) out.push(`${f}`);
        start = frames[i];
    }
    return out.join(",");
}

function frameChunker(frames, chunkSize) {
    if (!(chunkSize >= 1)) throw new Error(`invalid chunk size, must be positive number: ${chunkSize}`);
    const all = explode(frames);
    if (!all.length) throw new Error(`invalid range "${frames}": empty range`);
    const chunks = [];
    for (let i = 0; i < all.length; i += chunkSize) chunks.push(merge(all.slice(i, i + chunkSize)));
    return chunks;
}

const [script, jobPath] = process.argv.slice(2);
const recorded = JSON.parse(fs.readFileSync(jobPath, "utf8"));
const tasks = [];
const job = {
    ...recorded,
    created: new Date(recorded.created || Date.now()),
    addTask(task) { tasks.push(task); },
};
const author = {
    Task(name, type) {
        if (!String(name).trim() || !String(type).trim()) throw new Error("author.Task(name, type): both are required");
        const task = { name, type, commands: [], dependencies: [] };
        task.addCommand = (command) => task.commands.push(command);
        task.addDependency = (other) => task.dependencies.push(other.name);
        return task;
    },
    Command(name, parameters, totalStepCount = 0) { return { name, parameters, totalStepCount }; },
};
const context = vm.createContext({
    author, frameChunker, print: () => {}, alert: () => {}, formatTimestampLocal: (t) => t.toISOString(),
});
vm.runInContext(fs.readFileSync(script, "utf8"), context, { filename: script });
const jobType = vm.runInContext("typeof JOB_TYPE === 'undefined' ? null : JOB_TYPE", context);
try {
    vm.runInContext("compileJob", context)(job);
} catch (error) {
    console.log(JSON.stringify({ jobType, error: String(error) }));
    process.exit(1);
}
const authored = tasks.map(({ name, type, commands, dependencies }) => ({ name, type, commands, dependencies }));
console.log(JSON.stringify({ jobType, settings: job.settings, tasks: authored }));
