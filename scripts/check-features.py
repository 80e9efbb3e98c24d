"""Checks that `cargo build -p auv-cli` (the README's first command) and maturin's build of
auv-py resolve the same features for every dependency they share with the workspace's test
build (`cargo test --workspace`), so that one build reuses what the other compiled.

On a difference it prints the package and both feature sets and exits 1: pin the missing
features in that front end's Cargo.toml (build-time crates: crates/auv-vehicles/Cargo.toml).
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


workspace = features("--workspace", "-e", "normal,build,dev")
bad = []
for front in ("auv-cli", "auv-py"):
    alone = features("-p", front, "-e", "normal,build")
    bad += [
        f"  {front}: {p}: alone {sorted(alone[p])}, workspace {sorted(workspace.get(p, set()))}"
        for p in sorted(alone)
        if not alone[p] <= workspace.get(p, set())
    ]
if bad:
    print("check-features: a front end built alone and the workspace's test build resolve "
          "different features (pin them in its Cargo.toml):", file=sys.stderr)
    print("\n".join(bad), file=sys.stderr)
    sys.exit(1)
print("check-features: auv-cli and auv-py built alone resolve the workspace's features")
