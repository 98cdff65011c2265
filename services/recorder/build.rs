//! Stamps the recorder with the git commit the workspace was built from, so a recording names
//! the code that made it (`kennel.run`'s `kennel_commit`). `-dirty` follows the hash when a
//! tracked source file differed from that commit; `unknown` when the workspace is not a git
//! checkout's top (a source tarball, also one unpacked inside another repository).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace's source folders: a change in any of them may change a node's behaviour.
const SOURCES: [&str; 9] = [
    "Cargo.toml",
    "Cargo.lock",
    "shared_types",
    "robot_model",
    "sim_plant",
    "services",
    "orchestrator",
    "robots",
    "graphs",
];

fn main() {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // Cargo scans a folder for any changed file, so an edit anywhere in the sources (not only
    // in this crate) runs this again and the dirty mark stays true.
    for source in SOURCES {
        println!(
            "cargo:rerun-if-changed={}",
            workspace.join(source).display()
        );
    }
    // A commit, a checkout or a staged change moves one of these (a worktree has its own
    // HEAD and index, and shares the refs). Only existing paths: a missing one reruns always.
    let git_dir = git(&workspace, &["rev-parse", "--absolute-git-dir"]);
    let common_dir = git(
        &workspace,
        &["rev-parse", "--path-format=absolute", "--git-common-dir"],
    );
    let watched = [
        (&git_dir, "HEAD"),
        (&git_dir, "index"),
        (&common_dir, "refs"),
        (&common_dir, "packed-refs"),
    ];
    for (dir, file) in watched {
        if let Some(path) = dir.as_ref().map(|dir| PathBuf::from(dir).join(file))
            && path.exists()
        {
            println!("cargo:rerun-if-changed={}", path.display());
        }
    }
    println!("cargo:rustc-env=KENNEL_COMMIT={}", commit(&workspace));
}

fn commit(workspace: &Path) -> String {
    // Sources unpacked inside another repository (a tarball in a checkout) are not its
    // commit: git would walk up to it and, with untracked files hidden, call it clean.
    let top = git(workspace, &["rev-parse", "--show-toplevel"]).map(PathBuf::from);
    let ours = match (top.map(|t| t.canonicalize()), workspace.canonicalize()) {
        (Some(Ok(top)), Ok(workspace)) => top == workspace,
        _ => false,
    };
    let hash = git(workspace, &["rev-parse", "HEAD"]);
    let Some(hash) = hash.filter(|_| ours) else {
        return "unknown".into();
    };
    // Without optional locks git status does not refresh the index, whose change would run
    // this again at every build.
    let mut status = vec![
        "--no-optional-locks",
        "status",
        "--porcelain",
        "--untracked-files=no",
        "--",
    ];
    status.extend(SOURCES);
    match git(workspace, &status) {
        Some(changes) if changes.is_empty() => hash,
        Some(_) => format!("{hash}-dirty"),
        None => format!("{hash}-unknown-status"),
    }
}

/// A git command's trimmed output, or None when git is missing or fails (not a repository).
fn git(workspace: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(workspace)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}
