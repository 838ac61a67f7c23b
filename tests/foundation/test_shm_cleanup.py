"""bvi_cli.processes.remove_stale_shm on a stand-in /dev/shm and /proc: only the Fast DDS files no live process
holds (open or mapped) are removed, nothing else."""
import os

from bvi_cli.processes import remove_stale_shm, shm_segments_in_use


def test_held_segments_are_the_open_and_mapped_dev_shm_paths(tmp_path):
    proc = tmp_path / "proc"
    (proc / "123" / "fd").mkdir(parents=True)
    os.symlink("/dev/shm/fastrtps_open_el", proc / "123" / "fd" / "5")  # readlink only: need not exist here
    os.symlink("/dev/null", proc / "123" / "fd" / "6")
    (proc / "123" / "maps").write_text("7f00-7f10 rw-s 00000000 00:1a 42    /dev/shm/fastrtps_mapped (deleted)\n"
                                       "7f20-7f30 r-xp 00000000 00:1a 43    /usr/lib/libc.so.6\n"
                                       "7f40-7f50 rw-p 00000000 00:00 0\n")
    (proc / "self").mkdir()  # not a pid: skipped
    (proc / "999").mkdir()  # a process gone meanwhile (no fd, no maps): skipped
    assert shm_segments_in_use(str(proc)) == {"/dev/shm/fastrtps_open_el", "/dev/shm/fastrtps_mapped"}


def test_removes_stale_and_keeps_held(tmp_path, monkeypatch):
    import bvi_cli.processes as processes
    shm = tmp_path / "shm"
    shm.mkdir()
    for n in ("fastrtps_held", "fastrtps_stale", "fastrtps_stale_el", "sem.fastrtps_port7000_mutex", "other_file"):
        (shm / n).write_bytes(b"x")
    monkeypatch.setattr(processes, "shm_segments_in_use", lambda proc="/proc": {str(shm / "fastrtps_held")})
    removed = remove_stale_shm(str(shm))
    assert sorted(os.path.basename(r) for r in removed) == ["fastrtps_stale", "fastrtps_stale_el",
                                                            "sem.fastrtps_port7000_mutex"]
    assert sorted(os.listdir(shm)) == ["fastrtps_held", "other_file"]
    assert remove_stale_shm(str(tmp_path / "absent")) == []
