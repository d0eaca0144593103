//! Records the git commit the binary was built from (provenance of every output) and the
//! content hash of its sources (the key of every results cache: src/code_hash.rs).

#[path = "src/code_hash.rs"]
mod code_hash;

fn main() {
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let dirty = std::process::Command::new("git")
        // Generated outputs (the shipped report) do not make the code dirty. Read-only:
        // a plain `git status` refreshes and rewrites .git/index (in a fresh clone it does),
        // after this script's start, so the next cargo command reran it and rebuilt the
        // crate (43 s in CI between `cargo test` and `cargo run`).
        .args([
            "--no-optional-locks",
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
    let root =
        std::path::PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let hash = code_hash::hash(&root, &code_hash::ROOTS).expect("the sources are readable");
    println!("cargo:rustc-env=SHALE_DEM_CODE_HASH={hash}");
    println!(
        "cargo:rustc-env=SHALE_DEM_GIT_COMMIT={}{}",
        commit,
        if dirty { "-dirty" } else { "" }
    );
    // Rerun on every commit or checkout (the reflog grows) and on every edit of what the
    // binary is built from: with only HEAD and the index watched, a build after an unstaged
    // edit kept the last clean commit and no "-dirty".
    for path in [".git/HEAD", ".git/index", ".git/logs/HEAD"]
        .iter()
        .chain(&code_hash::ROOTS)
    {
        println!("cargo:rerun-if-changed={path}");
    }
}
