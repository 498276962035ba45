//! The Python package's own tests (python/tests, pytest), run from the environment that
//! `scripts/python-env.sh` makes (python/.venv), against this build's `raps` binary. Without
//! that environment the test prints a notice and passes, unless `RAPS_REQUIRE_PYTHON=1`
//! (CI sets it), when it fails, as the GPU tests do with `RAPS_REQUIRE_GPU=1`.

use crate::common::root;
use std::process::Command;

#[test]
fn python_package_tests_pass() {
    let py = root().join("python/.venv/bin/python");
    let ready = py.exists()
        && Command::new(&py)
            .args(["-c", "import raps, pytest, polars, pyarrow"])
            .status()
            .is_ok_and(|s| s.success());
    if !ready {
        let required = std::env::var("RAPS_REQUIRE_PYTHON").is_ok_and(|v| v == "1");
        assert!(
            !required,
            "RAPS_REQUIRE_PYTHON=1 but {} cannot import raps, pytest, polars and pyarrow: run scripts/python-env.sh",
            py.display()
        );
        eprintln!(
            "note: no Python environment at {} (scripts/python-env.sh makes one): the Python tests did not run",
            py.display()
        );
        return;
    }
    let out = Command::new(&py)
        .args([
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "python/tests",
        ])
        .current_dir(root())
        .env("RAPS_BIN", env!("CARGO_BIN_EXE_raps"))
        .env("NODEVICE_SELECT", "1")
        .output()
        .expect("running pytest");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pytest failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains(" passed"), "pytest ran no test:\n{text}");
}
