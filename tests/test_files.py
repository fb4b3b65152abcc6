"""secplan.files: the npz + manifest artefact shared by strategy files and checkpoints (D9)."""

import numpy as np
import pytest

from secplan.files import read_arrays, read_manifest, write_archive


class Bad(ValueError):
    pass


def test_archive_round_trip_and_errors_name_the_file_and_field(tmp_path):
    d = write_archive(tmp_path / "a", "a.npz", {"x": np.arange(3, dtype=np.int64)}, "a.json",
                      {"schema": "s", "schema_version": 2, "n": 3})
    assert read_manifest(d / "a.json", "s", 2, Bad) == {"schema": "s", "schema_version": 2, "n": 3}
    got = read_arrays(d / "a.npz", Bad)
    assert list(got) == ["x"] and got["x"].dtype == np.int64 and got["x"].tolist() == [0, 1, 2]
    with pytest.raises(Bad, match=r"a\.json: field 'schema' is 's', expected 't'"):
        read_manifest(d / "a.json", "t", 2, Bad)
    with pytest.raises(Bad, match=r"a\.json: field 'schema_version' is 2; this secplan reads 1"):
        read_manifest(d / "a.json", "s", 1, Bad)
    (d / "a.json").write_bytes(b"\xff\xfe{")
    with pytest.raises(Bad, match=r"a\.json: not valid JSON: not UTF-8"):
        read_manifest(d / "a.json", "s", 2, Bad)
    (d / "a.json").write_text("[1]")
    with pytest.raises(Bad, match=r"a\.json: must hold one JSON object"):
        read_manifest(d / "a.json", "s", 2, Bad)
    (d / "a.npz").write_bytes((d / "a.npz").read_bytes()[:20])
    with pytest.raises(Bad, match=r"a\.npz: not a readable numpy archive"):
        read_arrays(d / "a.npz", Bad)
