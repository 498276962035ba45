//! Sharded sweeps on a real Slurm: `scripts/slurm-local.sh` starts a single-node cluster
//! (munge, slurmctld and slurmd on localhost), `scripts/slurm-sweep.sh` (the README's
//! recipe, verbatim) submits a grid sweep and a fleet sweep as `sbatch --array` jobs, waits,
//! merges and compares with single runs; the test checks the byte identity itself too.
//! Without Slurm (or root) it skips with a note, unless `RAPS_REQUIRE_SLURM=1` (CI), when it
//! fails.

use crate::common::repo;
use std::path::Path;
use std::process::Command;

/// Stops the cluster's daemons however the test ends.
struct Cluster<'a>(&'a Path);

impl Drop for Cluster<'_> {
    fn drop(&mut self) {
        let _ = Command::new(repo("scripts/slurm-local.sh"))
            .arg("stop")
            .arg(self.0)
            .status();
    }
}

#[test]
fn sharded_sweeps_on_slurm_merge_to_what_single_runs_write() {
    let require = std::env::var("RAPS_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    let dir = tempfile::tempdir().unwrap();
    let cluster = dir.path().join("cluster");
    let started = Command::new(repo("scripts/slurm-local.sh"))
        .arg("start")
        .arg(&cluster)
        .output()
        .unwrap();
    let _guard = Cluster(&cluster);
    if !started.status.success() {
        let why = String::from_utf8_lossy(&started.stderr);
        assert!(
            !require,
            "RAPS_REQUIRE_SLURM=1 but Slurm did not start: {why}"
        );
        eprintln!("slurm test skipped (set RAPS_REQUIRE_SLURM=1 to fail instead): {why}");
        return;
    }
    let out = dir.path().join("out");
    let run = Command::new(repo("scripts/slurm-sweep.sh"))
        .arg(&out)
        .current_dir(repo(""))
        .env("SLURM_CONF", cluster.join("slurm.conf"))
        .env("RAPS", env!("CARGO_BIN_EXE_raps"))
        .env("SHARDS", "3")
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{said}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        said.contains("3-task arrays merged; byte-identical"),
        "{said}"
    );
    // Three array tasks each wrote a shard, and the merges equal the single runs.
    for (part, n) in [("sweep/nycc.", 3), ("fleet/f.", 3)] {
        for k in 0..n {
            let p = out.join(format!("{part}{k}.csv"));
            assert!(p.is_file(), "{} missing", p.display());
        }
    }
    for (merged, single) in [
        ("nycc.csv", "nycc.single.csv"),
        ("fleet.csv", "fleet.single.csv"),
    ] {
        let a = std::fs::read(out.join(merged)).unwrap();
        assert!(a.len() > 1000, "{merged} is {} bytes", a.len());
        assert_eq!(a, std::fs::read(out.join(single)).unwrap(), "{merged}");
    }
}

#[test]
fn the_readme_slurm_recipe_is_the_tested_script() {
    let script = std::fs::read_to_string(repo("scripts/slurm-sweep.sh")).unwrap();
    let readme = std::fs::read_to_string(repo("README.md")).unwrap();
    assert!(
        readme.contains(&format!("```sh\n{script}```")),
        "README.md must show scripts/slurm-sweep.sh verbatim"
    );
}
