//! The container and Kubernetes files of deploy/, checked as far as this machine can (no
//! container engine or cluster runs here): the Dockerfile copies what exists and builds the
//! binary the manifest runs; the Indexed Job parses, its shard count is its completions, its
//! image is the Dockerfile's and its config is shipped. What is not tested here: building the
//! image and running the Job (say so in README).

use std::path::Path;

fn repo(path: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn read(path: &str) -> String {
    std::fs::read_to_string(repo(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The image tag the Dockerfile's instructions build: crashsweep at the crate's version.
fn image_tag() -> String {
    format!("crashsweep:{}", env!("CARGO_PKG_VERSION"))
}

#[test]
fn the_dockerfile_copies_what_exists_and_builds_the_binary() {
    let text = read("deploy/Dockerfile");
    assert!(
        text.contains(&format!(
            "docker build -f deploy/Dockerfile -t {} .",
            image_tag()
        )),
        "the Dockerfile says how to build {}",
        image_tag()
    );
    let mut stages = 0;
    for line in text.lines().map(str::trim) {
        if line.starts_with("FROM ") {
            stages += 1;
        }
        let Some(rest) = line.strip_prefix("COPY ") else {
            continue;
        };
        if rest.starts_with("--from=") {
            assert!(
                rest.contains("/target/release/crashsweep /usr/local/bin/crashsweep"),
                "{line}"
            );
            continue;
        }
        let parts: Vec<&str> = rest.split_whitespace().collect();
        for source in &parts[..parts.len() - 1] {
            assert!(
                repo(source).exists(),
                "{line}: {source} is not in the repository"
            );
        }
    }
    assert_eq!(stages, 2, "a build stage and a runtime stage");
    assert!(text.contains("cargo build --release --locked --bin crashsweep"));
    assert!(
        text.contains("mesa-vulkan-drivers"),
        "lavapipe in the runtime image"
    );
    // The build image's Rust is one the locked dependencies accept.
    let rust = text
        .lines()
        .find_map(|l| l.strip_prefix("FROM rust:"))
        .and_then(|v| v.split(['-', ' ']).next())
        .expect("a rust: build image");
    let minor: u32 = rust.split('.').nth(1).unwrap().parse().unwrap();
    assert!(
        minor >= 89,
        "rust:{rust}: the locked nalgebra and statrs need 1.89"
    );
}

#[test]
fn the_indexed_job_parses_and_agrees_with_the_image_and_configs() {
    let doc: serde_yaml::Value = serde_yaml::from_str(&read("deploy/k8s_indexed_job.yaml"))
        .expect("deploy/k8s_indexed_job.yaml parses as YAML");
    assert_eq!(doc["apiVersion"].as_str(), Some("batch/v1"));
    assert_eq!(doc["kind"].as_str(), Some("Job"));
    let spec = &doc["spec"];
    assert_eq!(spec["completionMode"].as_str(), Some("Indexed"));
    let completions = spec["completions"].as_u64().expect("completions");
    let container = &spec["template"]["spec"]["containers"][0];
    assert_eq!(container["image"].as_str(), Some(image_tag().as_str()));
    let shards = container["env"]
        .as_sequence()
        .unwrap()
        .iter()
        .find(|e| e["name"].as_str() == Some("CRASHSWEEP_SHARDS"))
        .and_then(|e| e["value"].as_str())
        .expect("CRASHSWEEP_SHARDS is set");
    assert_eq!(
        shards.parse::<u64>().unwrap(),
        completions,
        "the shard count is the Job's completions"
    );
    let args = container["args"][0].as_str().unwrap();
    assert!(
        args.contains("--out /results/shard-$(JOB_COMPLETION_INDEX)"),
        "{args}"
    );
    let config = args
        .split_whitespace()
        .find_map(|w| w.strip_prefix("/app/configs/"))
        .expect("a config under /app/configs");
    assert!(
        repo(&format!("configs/{config}")).exists(),
        "{config} is shipped"
    );
    let mount = &container["volumeMounts"][0];
    assert_eq!(mount["mountPath"].as_str(), Some("/results"));
}
