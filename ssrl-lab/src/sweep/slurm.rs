//! A sweep as a Slurm job array: the array's batch script and its merge job's.

use std::path::{Path, PathBuf};

use super::Sweep;
impl Sweep {
    /// The Slurm batch script that runs this sweep as a job array of `tasks` tasks:
    /// task `i` runs shard `i/tasks` with `cpus_per_task` threads. `binary`, `config`
    /// and `out` are absolute paths; `cwd` is the job's working folder.
    pub fn slurm_script(&self, paths: &SlurmPaths, tasks: usize) -> String {
        let cpus = self.slurm.cpus_per_task.unwrap_or(1);
        let mut s = String::new();
        s.push_str("#!/bin/bash\n");
        s.push_str(&format!(
            "# Written by `sim-host sweep slurm`: the sweep {} ({} cells) as a Slurm job\n\
             # array of {tasks} tasks; task i runs the cells whose index is i modulo {tasks}.\n\
             # Submit with `sbatch {}`; when every task is done, `sim-host sweep merge` (or\n\
             # merge.sbatch) builds the aggregate. Rerunning a task skips its finished cells.\n",
            self.source.name,
            self.cells.len(),
            paths.script.display()
        ));
        s.push_str(&format!("#SBATCH --job-name=sweep-{}\n", self.name));
        s.push_str(&format!("#SBATCH --array=0-{}\n", tasks.saturating_sub(1)));
        s.push_str("#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={cpus}\n"));
        s.push_str(&paths.log_and_working_folder("task-%a.log"));
        if let Some(t) = &self.slurm.time {
            s.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(p) = &self.slurm.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        for o in &self.slurm.options {
            s.push_str(&format!("#SBATCH {o}\n"));
        }
        s.push_str("set -euo pipefail\n");
        let nice = match self.slurm.nice {
            Some(n) => format!("nice -n {n} "),
            None => String::new(),
        };
        s.push_str(&format!(
            "exec {nice}{} sweep --config {} --out {} --shard \"${{SLURM_ARRAY_TASK_ID}}/{tasks}\" --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n",
            shell_quote(&paths.binary),
            shell_quote(&paths.config),
            shell_quote(&paths.out),
        ));
        s
    }

    /// The script of the job that merges the cells once the array is done.
    pub fn merge_script(&self, paths: &SlurmPaths) -> String {
        format!(
            "#!/bin/bash\n\
             # Written by `sim-host sweep slurm`: builds the aggregate of the sweep {} from\n\
             # the cells that exist (submit it with --dependency=afterany:<array job id>).\n\
             #SBATCH --job-name=merge-{}\n\
             #SBATCH --ntasks=1\n\
             #SBATCH --cpus-per-task=1\n\
             {}\
             set -euo pipefail\n\
             exec {} sweep merge --config {} --out {}\n",
            self.source.name,
            self.name,
            paths.log_and_working_folder("merge.log"),
            shell_quote(&paths.binary),
            shell_quote(&paths.config),
            shell_quote(&paths.out),
        )
    }
}

/// The absolute paths a batch script names.
#[derive(Clone, Debug)]
pub struct SlurmPaths {
    /// The `sim-host` binary.
    pub binary: PathBuf,
    /// The sweep file.
    pub config: PathBuf,
    /// The sweep's output folder.
    pub out: PathBuf,
    /// The job's working folder.
    pub cwd: PathBuf,
    /// Where the array script goes.
    pub script: PathBuf,
    /// Where the tasks' logs go (it must exist before the job starts).
    pub logs: PathBuf,
}

impl SlurmPaths {
    /// The `#SBATCH` lines of a job's log, `log` in the logs folder (a Slurm file-name
    /// pattern: `%a` is the array task), and its working folder.
    fn log_and_working_folder(&self, log: &str) -> String {
        format!(
            "#SBATCH --output={}\n#SBATCH --chdir={}\n",
            sbatch_quote(&format!("{}/{log}", slurm_escape(&self.logs))),
            sbatch_quote(&self.cwd.display().to_string())
        )
    }

    /// Refuses a path an `#SBATCH` line cannot carry: sbatch reads a double-quoted
    /// value up to the next `"`, and a line ends the option.
    pub fn check(&self) -> Result<(), String> {
        for (what, path) in [
            ("the working folder", &self.cwd),
            ("the logs folder", &self.logs),
        ] {
            let s = path.display().to_string();
            if s.contains(['"', '\n', '\r']) {
                return Err(format!(
                    "{what} {s:?} holds a double quote or a line break, which an #SBATCH line cannot carry: run from, and write into, folders without them"
                ));
            }
        }
        Ok(())
    }
}

/// `value` as an `#SBATCH` option's value: double-quoted when it holds anything but
/// safe characters (sbatch splits its lines at spaces, and honours double quotes).
fn sbatch_quote(value: &str) -> String {
    if plain(value, "%") {
        value.to_string()
    } else {
        format!("\"{value}\"")
    }
}

/// A folder in a Slurm file-name pattern: its own `%` doubled (`%%` is a literal `%`;
/// `%a` and the like are Slurm's).
fn slurm_escape(path: &Path) -> String {
    path.display().to_string().replace('%', "%%")
}

/// Whether `s` needs no quoting: letters, digits, `/._-+=:,` and `also`.
fn plain(s: &str, also: &str) -> bool {
    s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,".contains(c) || also.contains(c))
}

fn shell_quote(path: &Path) -> String {
    let s = path.display().to_string();
    if plain(&s, "") {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
