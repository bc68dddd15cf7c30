//! Embeds every file under web/ in the binary, so `hdwa serve` works from any folder.

use std::fmt::Write;
use std::path::Path;

fn walk(dir: &Path, root: &Path, out: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.flatten().collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            walk(&p, root, out);
        } else if matches!(p.extension().and_then(|e| e.to_str()), Some("html" | "js" | "css" | "json" | "svg")) {
            // Docs and the README's screenshot live beside the page but are not part of it.
            out.push(p.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/"));
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("web");
    println!("cargo:rerun-if-changed=web");
    // A binary without its page would answer 404 at `/` and look fine otherwise, so a build
    // that cannot read the page fails here instead (seen once: a target/ shared with a deleted
    // worktree kept a build script output that embedded nothing).
    let index = root.join("index.html");
    if !index.is_file() {
        panic!(
            "web/index.html not found at {}: the page is embedded at build time, build from a checkout that has web/",
            index.display()
        );
    }
    let mut files = Vec::new();
    walk(&root, &root, &mut files);
    let mut code = String::from("pub static FILES: &[(&str, &[u8])] = &[\n");
    for f in &files {
        println!("cargo:rerun-if-changed=web/{f}");
        let _ = writeln!(code, "    ({f:?}, include_bytes!({:?})),", root.join(f).display().to_string());
    }
    code.push_str("];\n");
    std::fs::write(Path::new(&std::env::var("OUT_DIR").unwrap()).join("web_files.rs"), code).unwrap();
}
