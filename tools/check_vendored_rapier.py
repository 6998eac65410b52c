#!/usr/bin/env python3
"""Checks that third_party/rapier3d is rapier3d 0.36.1 as the Rust package registry ships it
plus exactly third_party/rapier3d-sparse-mass-matrix.patch, and nothing else.

The registry's archive is fetched by cargo itself (a throwaway package that depends on
rapier3d =0.36.1), its sha256 checked against the one the workspace's lock file held before the
crate was vendored, unpacked, patched with `git apply`, and compared file by file with the
vendored folder.

    python3 tools/check_vendored_rapier.py                # the check (CI runs it)
    python3 tools/check_vendored_rapier.py --write-patch  # rewrite the patch from the folder
"""

import argparse
import filecmp
import glob
import hashlib
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

VERSION = "0.36.1"
SHA256 = "033e2edc815d61ab97bd74ed5d1cbea5ebe575218774a7cfedbd3551f0033317"
ROOT = Path(__file__).resolve().parent.parent
VENDORED = ROOT / "third_party" / "rapier3d"
PATCH = ROOT / "third_party" / "rapier3d-sparse-mass-matrix.patch"
# Left by building or testing inside the folder; never part of the crate.
IGNORED = {"target", ".git"}


def fail(message):
    print(f"check_vendored_rapier: {message}", file=sys.stderr)
    sys.exit(1)


def registry_archive(work):
    """The registry's rapier3d archive, fetched by cargo into its cache, checked."""
    package = work / "fetch"
    (package / "src").mkdir(parents=True)
    (package / "src" / "lib.rs").write_text("")
    (package / "Cargo.toml").write_text(
        '[package]\nname = "fetch-rapier3d"\nversion = "0.0.0"\nedition = "2021"\n\n'
        f'[dependencies]\nrapier3d = "={VERSION}"\n'
    )
    result = subprocess.run(
        ["cargo", "fetch", "--quiet", "--manifest-path", str(package / "Cargo.toml")],
        capture_output=True,
        text=True,
    )
    if result.returncode != 0:
        fail(f"cargo could not fetch rapier3d {VERSION}: {result.stderr.strip()}")
    cargo_home = Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))
    found = glob.glob(str(cargo_home / "registry" / "cache" / "*" / f"rapier3d-{VERSION}.crate"))
    if not found:
        fail(f"rapier3d-{VERSION}.crate is not in {cargo_home}/registry/cache after cargo fetch")
    archive = Path(found[0])
    digest = hashlib.sha256(archive.read_bytes()).hexdigest()
    if digest != SHA256:
        fail(f"{archive} has sha256 {digest}, not the {SHA256} this check knows")
    return archive


def unpack(archive, into):
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into / f"rapier3d-{VERSION}"


def git(*args, cwd):
    result = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if result.returncode != 0:
        fail(f"git {' '.join(args)} failed: {result.stderr.strip()}")
    return result.stdout


def files(tree):
    return sorted(
        str(path.relative_to(tree))
        for path in tree.rglob("*")
        if path.is_file() and path.relative_to(tree).parts[0] not in IGNORED
    )


def check(pristine):
    git("apply", "--whitespace=nowarn", str(PATCH), cwd=pristine)
    expected, vendored = files(pristine), files(VENDORED)
    extra = sorted(set(vendored) - set(expected))
    missing = sorted(set(expected) - set(vendored))
    differing = [
        name
        for name in expected
        if name in vendored
        and not filecmp.cmp(pristine / name, VENDORED / name, shallow=False)
    ]
    problems = (
        [f"{name} is not in the registry's crate" for name in extra]
        + [f"{name} is missing" for name in missing]
        + [f"{name} differs from the registry's with the patch" for name in differing]
    )
    if problems:
        fail(
            "third_party/rapier3d is not rapier3d "
            f"{VERSION} plus {PATCH.name}: " + "; ".join(problems)
        )
    print(
        f"third_party/rapier3d is rapier3d {VERSION} (sha256 {SHA256[:12]}...) "
        f"plus {PATCH.name}: {len(expected)} files"
    )


def write_patch(pristine):
    """The folder's difference from the registry's crate, as a patch with a/ and b/ paths."""
    git("init", "--quiet", cwd=pristine)
    git("add", "--all", cwd=pristine)
    git("-c", "user.name=check", "-c", "user.email=check@localhost", "commit", "--quiet",
        "-m", f"rapier3d {VERSION}", cwd=pristine)
    for name in files(pristine):
        (pristine / name).unlink()
    for name in files(VENDORED):
        target = pristine / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(VENDORED / name, target)
    git("add", "--all", cwd=pristine)
    diff = git("diff", "--cached", "--no-color", "--no-ext-diff", cwd=pristine)
    tmp = PATCH.with_suffix(".patch.tmp")
    tmp.write_text(diff)
    os.replace(tmp, PATCH)
    print(f"wrote {PATCH.relative_to(ROOT)} ({len(diff.splitlines())} lines)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--write-patch",
        action="store_true",
        help="rewrite the patch file from the vendored folder instead of checking",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        pristine = unpack(registry_archive(work), work / "crate")
        if args.write_patch:
            write_patch(pristine)
        else:
            check(pristine)


if __name__ == "__main__":
    main()
