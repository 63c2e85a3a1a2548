"""The GIL is released while keyfit fits: 4 Python threads fitting 4 clips give the same bytes
as one after another."""
import concurrent.futures

import keyfit


def test_four_threads_write_what_one_writes(mocap, tmp_path):
    clips = sorted(mocap.glob("*.bvh"))[:4]
    assert len(clips) == 4

    def run(clip, tag):
        out = tmp_path / f"{clip.stem}.{tag}.keys.json"
        keyfit.fit(clip, keys="per-joint", threads=1).write(out)
        return out.read_bytes()

    one = [run(c, "one") for c in clips]
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        four = list(pool.map(run, clips, ["four"] * 4))
    assert one == four
