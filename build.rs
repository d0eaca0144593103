//! Records the git commit the binary was built from (provenance of every output).

fn main() {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let dirty = std::process::Command::new("git")
        // Generated outputs (the shipped report) do not make the code dirty.
        .args([
            "status",
            "--porcelain",
            "--untracked-files=no",
            "--",
            ".",
            ":!reports",
        ])
        .output()
        .ok()
        .map(|o| !o.stdout.is_empty())
        .unwrap_or(false);
    println!(
        "cargo:rustc-env=SHALE_DEM_GIT_COMMIT={}{}",
        commit,
        if dirty { "-dirty" } else { "" }
    );
    // Rerun on every commit or checkout (the reflog grows) and on every edit of what the
    // binary is built from: with only HEAD and the index watched, a build after an unstaged
    // edit kept the last clean commit and no "-dirty".
    for path in [
        ".git/HEAD",
        ".git/index",
        ".git/logs/HEAD",
        "src",
        "Cargo.toml",
        "build.rs",
    ] {
        println!("cargo:rerun-if-changed={path}");
    }
}
