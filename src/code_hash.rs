//! A content hash of the files the binary is built from, the key of every cache of results.
//!
//! The git commit names the code in an output's provenance, but it is a poor cache key: a
//! commit that only edits the README invalidates every cached simulation (a calibration can
//! no longer resume), and two different uncommitted edits both build as `<commit>-dirty`, so
//! they would share cached results. This hash changes exactly when a file under [`ROOTS`]
//! changes. `build.rs` computes it (it includes this file) and the crate gets it as
//! [`crate::simulate::CODE_HASH`].

use std::path::{Path, PathBuf};

/// What the binary is built from, relative to the package root.
pub const ROOTS: [&str; 4] = ["src", "build.rs", "Cargo.toml", "Cargo.lock"];

/// 64-bit FNV-1a over `bytes`, continuing from `h`. Not cryptographic: a cache key.
fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Every file under `roots` (a root may be a file; a missing root is skipped), relative to
/// `base`, sorted, with `/` as the separator whatever the platform.
pub fn files(base: &Path, roots: &[&str]) -> std::io::Result<Vec<String>> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
        for entry in std::fs::read_dir(dir)? {
            let path = entry?.path();
            if path.is_dir() {
                walk(&path, out)?;
            } else {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut found = Vec::new();
    for root in roots {
        let path = base.join(root);
        if path.is_dir() {
            walk(&path, &mut found)?;
        } else if path.is_file() {
            found.push(path);
        }
    }
    let mut rel: Vec<String> = found
        .iter()
        .filter_map(|p| p.strip_prefix(base).ok())
        .map(|p| {
            p.components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join("/")
        })
        .collect();
    rel.sort();
    Ok(rel)
}

/// The hash of every file under `roots`: each file's relative path, length and bytes, in path
/// order, as 16 hex digits.
pub fn hash(base: &Path, roots: &[&str]) -> std::io::Result<String> {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for rel in files(base, roots)? {
        let bytes = std::fs::read(base.join(&rel))?;
        h = fnv1a(h, rel.as_bytes());
        h = fnv1a(h, &[0]);
        h = fnv1a(h, &(bytes.len() as u64).to_le_bytes());
        h = fnv1a(h, &bytes);
    }
    Ok(format!("{h:016x}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_matches_the_published_test_vector() {
        // FNV-1a 64 of "a" (Fowler, Noll, Vo: the reference test suite).
        assert_eq!(fnv1a(0xcbf2_9ce4_8422_2325, b"a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn the_hash_changes_with_a_byte_or_a_name_and_not_with_the_order_files_were_made() {
        let base = std::env::temp_dir().join(format!("shale-dem-code-hash-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let make = |order: &[(&str, &str)]| {
            let _ = std::fs::remove_dir_all(&base);
            std::fs::create_dir_all(base.join("src/dem")).unwrap();
            for (p, text) in order {
                std::fs::write(base.join(p), text).unwrap();
            }
            hash(&base, &ROOTS).unwrap()
        };
        let a = make(&[
            ("src/lib.rs", "fn a() {}"),
            ("src/dem/x.rs", "1"),
            ("build.rs", ""),
        ]);
        let b = make(&[
            ("build.rs", ""),
            ("src/dem/x.rs", "1"),
            ("src/lib.rs", "fn a() {}"),
        ]);
        assert_eq!(a, b);
        assert_eq!(a.len(), 16);
        let byte = make(&[
            ("src/lib.rs", "fn b() {}"),
            ("src/dem/x.rs", "1"),
            ("build.rs", ""),
        ]);
        assert_ne!(a, byte);
        let renamed = make(&[
            ("src/lib.rs", "fn a() {}"),
            ("src/dem/y.rs", "1"),
            ("build.rs", ""),
        ]);
        assert_ne!(a, renamed);
        // A file's bytes cannot move into the next one's name unnoticed (lengths are hashed).
        let moved = make(&[
            ("src/lib.rs", "fn a() {}1"),
            ("src/dem/x.rs", ""),
            ("build.rs", ""),
        ]);
        assert_ne!(a, moved);
        assert_eq!(
            files(&base, &ROOTS).unwrap(),
            vec!["build.rs", "src/dem/x.rs", "src/lib.rs"]
        );
        std::fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn the_built_in_hash_is_that_of_the_sources_it_was_built_from() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        assert_eq!(crate::simulate::CODE_HASH, hash(root, &ROOTS).unwrap());
    }
}
