//! The Python package (python/, `import crashsweep`): its pytest suite (python/tests) run
//! against the installed wheel, with this build's `crashsweep` binary as the command line the
//! package is compared with. Needs a Python where `pip install ./python` installed the
//! package with its test extras (`CRASHSWEEP_PYTHON`, else `python3`); without one the test
//! prints SKIP, and fails when `CRASHSWEEP_REQUIRE_PYTHON_PACKAGE=1` (CI, whose `.ci/run`
//! builds the wheel with maturin first).

use std::path::Path;
use std::process::Command;

/// The Python with the package and its test modules, if there is one.
fn python() -> Option<String> {
    let py = std::env::var("CRASHSWEEP_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&py)
        .args([
            "-c",
            "import crashsweep, pytest, SALib, nbclient, tqdm; print(crashsweep.__file__)",
        ])
        .output();
    if let Ok(o) = &probe {
        if o.status.success() {
            return Some(py);
        }
    }
    let why = "no Python with the crashsweep package and its test extras (`pip install \
               './python[test]'`, and set CRASHSWEEP_PYTHON)";
    if std::env::var("CRASHSWEEP_REQUIRE_PYTHON_PACKAGE").as_deref() == Ok("1") {
        panic!("CRASHSWEEP_REQUIRE_PYTHON_PACKAGE=1 but {why}");
    }
    eprintln!("SKIP the_python_package_passes_its_pytest_suite: {why}");
    None
}

#[test]
fn the_python_package_passes_its_pytest_suite() {
    let Some(py) = python() else {
        return;
    };
    // Not beside the resume test whose kill moments are timed against a reference run.
    let _alone = crate::common::timed();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The installed package's Python files are this checkout's (a wheel of an older checkout
    // would test other code).
    let check = "import crashsweep, pathlib, sys; src = pathlib.Path(sys.argv[1]); \
                 pkg = pathlib.Path(crashsweep.__file__).parent; \
                 stale = [p.name for p in src.glob('*.py') if (pkg / p.name).read_bytes() != p.read_bytes()]; \
                 sys.exit('stale: ' + ', '.join(stale) + ' (pip install ./python again)' if stale else 0)";
    let o = Command::new(&py)
        .args(["-c", check])
        .arg(root.join("python/crashsweep"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(&py)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs"])
        .arg(root.join("python/tests"))
        .env("CRASHSWEEP_BIN", env!("CARGO_BIN_EXE_crashsweep"))
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    println!("{out}");
    assert!(
        o.status.success(),
        "pytest failed:\n{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
