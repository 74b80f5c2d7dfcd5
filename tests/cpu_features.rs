//! The x86-64-v3 build (`.cargo/config.toml`) on CPUs emulated by `qemu-x86_64`: on one without
//! AVX (Nehalem) or with AVX but not AVX2 and FMA (Sandy Bridge) the binary refuses with its
//! message and exit 2 instead of dying of an illegal instruction; on one with them (Haswell)
//! it runs. With no qemu-x86_64 on the PATH
//! the test prints SKIP, and fails when `CRASHSWEEP_REQUIRE_QEMU=1` (CI).

use std::process::Command;

fn qemu(cpu: &str) -> Option<std::process::Output> {
    Command::new("qemu-x86_64")
        .args(["-cpu", cpu, env!("CARGO_BIN_EXE_crashsweep"), "--version"])
        .output()
        .ok()
}

#[test]
fn an_x86_64_v3_build_refuses_an_older_cpu_with_a_message() {
    if !cfg!(all(target_arch = "x86_64", target_feature = "avx2")) {
        println!(
            "SKIP an_x86_64_v3_build_refuses_an_older_cpu_with_a_message: not an x86-64-v3 build"
        );
        return;
    }
    let Some(old) = qemu("Nehalem") else {
        let why = "no qemu-x86_64 on the PATH (apt-get install qemu-user)";
        if std::env::var("CRASHSWEEP_REQUIRE_QEMU").as_deref() == Ok("1") {
            panic!("CRASHSWEEP_REQUIRE_QEMU=1 but {why}");
        }
        println!("SKIP an_x86_64_v3_build_refuses_an_older_cpu_with_a_message: {why}");
        return;
    };
    for (cpu, run) in [("Nehalem", Some(old)), ("SandyBridge", qemu("SandyBridge"))] {
        let run = run.expect("qemu-x86_64 ran once already");
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(
            run.status.code(),
            Some(2),
            "{cpu}: {:?}\n{stderr}",
            run.status
        );
        assert!(
            stderr.contains("built for x86-64-v3")
                && stderr.contains("RUSTFLAGS=\"-C target-cpu=x86-64\""),
            "{cpu}: {stderr}"
        );
        assert!(run.stdout.is_empty(), "{cpu}");
    }
    let new = qemu("Haswell").expect("qemu-x86_64 ran once already");
    assert!(
        new.status.success(),
        "Haswell: {:?}\n{}",
        new.status,
        String::from_utf8_lossy(&new.stderr)
    );
    assert!(String::from_utf8_lossy(&new.stdout).starts_with("crashsweep "));
}
