"""in_progress.py carries a stopped run directory's resumable state through the repository and
back byte for byte (CI runs it with `python3 -m unittest discover -s tools/reproduction`)."""

import contextlib
import io
import os
import tempfile
import unittest

import in_progress


class SaveAndRestore(unittest.TestCase):
    def test_a_saved_run_comes_back_byte_for_byte_with_its_newest_checkpoint(self):
        with tempfile.TemporaryDirectory() as tmp:
            run = os.path.join(tmp, "runs", "100-seed1")
            os.makedirs(run)
            files = {
                "config.toml": b"niches = 100\n",
                "checkpoint-00000004.bin": b"old",
                "checkpoint-00000009.bin": b"\x00new\xff",
                "log.dat": b"12 1 0.5 0.5\n24 2 0.6 0.55\n",
                "progress.jsonl": b'{"generation": 1}\n',
                "centroids_100_6.dat": b"0.5 0.5\n",
                "archive_20004.dat": b"0.4 0.5 0.5 0.5 0.5 0.1\n",
            }
            for name, data in files.items():
                with open(os.path.join(run, name), "wb") as f:
                    f.write(data)
            store = os.path.join(tmp, "store")
            saved = in_progress.save(run, store)
            self.assertEqual(sorted(os.listdir(saved)), [
                "archive_20004.dat.gz", "centroids_100_6.dat", "checkpoint-00000009.bin",
                "config.toml", "log.dat.gz", "progress.jsonl.gz"])
            back = os.path.join(tmp, "again")
            in_progress.restore(saved, back)
            for name in ["config.toml", "centroids_100_6.dat", "checkpoint-00000009.bin", "log.dat",
                         "progress.jsonl", "archive_20004.dat"]:
                with open(os.path.join(back, name), "rb") as f:
                    self.assertEqual(f.read(), files[name], name)
            self.assertFalse(os.path.exists(os.path.join(back, "checkpoint-00000004.bin")))
            # A run directory that holds a run is never overwritten.
            with self.assertRaises(SystemExit):
                in_progress.restore(saved, back)

    def test_restore_all_puts_back_every_saved_map_but_those_already_there(self):
        with tempfile.TemporaryDirectory() as tmp:
            store, maps = os.path.join(tmp, "store"), os.path.join(tmp, "maps")
            for name in ("100-seed2", "200-seed2"):
                run = os.path.join(tmp, "runs", name)
                os.makedirs(run)
                for file, data in (("config.toml", name), ("checkpoint-00000001.bin", "c")):
                    with open(os.path.join(run, file), "w") as f:
                        f.write(data)
                in_progress.save(run, store)
            os.makedirs(os.path.join(maps, "200-seed2"))
            with open(os.path.join(maps, "200-seed2", "config.toml"), "w") as f:
                f.write("a run of its own")
            with contextlib.redirect_stderr(io.StringIO()):
                self.assertEqual(in_progress.restore_all(store, maps), ["100-seed2"])
            with open(os.path.join(maps, "100-seed2", "config.toml")) as f:
                self.assertEqual(f.read(), "100-seed2")
            with open(os.path.join(maps, "200-seed2", "config.toml")) as f:
                self.assertEqual(f.read(), "a run of its own")

    def test_a_run_without_a_checkpoint_is_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(tmp, "config.toml"), "w") as f:
                f.write("niches = 100\n")
            with self.assertRaises(SystemExit):
                in_progress.save(tmp, os.path.join(tmp, "store"))


if __name__ == "__main__":
    unittest.main()
