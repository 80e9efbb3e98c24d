"""Checks that `cargo build -p auv-cli` (the README's first command) resolves the same features
for every dependency it shares with the workspace's test build (`cargo test --workspace`), so
that the test build reuses the CLI's compiled dependencies instead of compiling them again.

On a difference it prints the package and both feature sets and exits 1: pin the missing
features in crates/auv-cli/Cargo.toml (build-time crates: crates/auv-vehicles/Cargo.toml).
"""

import re
import subprocess
import sys


def features(*args):
    out = subprocess.run(
        ["cargo", "tree", *args, "-f", "{p}|{f}", "--prefix", "none"],
        check=True, capture_output=True, text=True,
    ).stdout
    found = {}
    for line in out.splitlines():
        if "|" not in line:
            continue
        package, feats = line.split("|", 1)
        package = re.sub(r" \(.*", "", package.strip())
        feats = feats.replace("(*)", "").strip()
        found.setdefault(package, set()).add(feats)
    return found


cli = features("-p", "auv-cli", "-e", "normal,build")
workspace = features("--workspace", "-e", "normal,build,dev")
bad = [
    f"  {p}: CLI {sorted(cli[p])}, workspace {sorted(workspace.get(p, set()))}"
    for p in sorted(cli)
    if not cli[p] <= workspace.get(p, set())
]
if bad:
    print("check-features: the CLI's build and the workspace's test build resolve different "
          "features (pin them in crates/auv-cli/Cargo.toml):", file=sys.stderr)
    print("\n".join(bad), file=sys.stderr)
    sys.exit(1)
print(f"check-features: auv-cli and the workspace resolve the same features for {len(cli)} packages")
