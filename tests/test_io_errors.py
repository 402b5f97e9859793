"""Every bad input raises InputError naming the file, never a raw library error."""

import struct

import cv2
import numpy as np
import pytest

from stairsense.errors import InputError
from stairsense.io import (
    PointCloud,
    load_frame,
    read_camera,
    read_color,
    read_depth,
    read_pclzf_color,
    read_pclzf_depth,
    read_point_cloud,
    write_camera,
    write_color,
    write_depth_png,
    write_point_cloud,
)
from stairsense.types import CameraIntrinsics

CAMERA = CameraIntrinsics(8, 6, 10.0, 10.0, 4.0, 3.0)
CAMERA_JSON = '{"width": 8, "height": 6, "fx": 10, "fy": 10, "cx": 4, "cy": 3}'


def raises_naming(path, match: str = ""):
    """pytest.raises(InputError) whose message names ``path``'s file and matches ``match``."""
    return pytest.raises(InputError, match=rf"{path.name}.*{match}")


def depth_png(path, shape=(6, 8)):
    write_depth_png(path, np.full(shape, 1.5, dtype=np.float32))
    return path


def cloud_file(path, encoding="binary"):
    """An organized 20x10 PCD/PLY with colours, on a coarse grid so that LZF compresses it."""
    rng = np.random.default_rng(0)
    points = rng.integers(-20, 20, (200, 3)) * np.float32(0.05)
    colors = rng.integers(0, 256, (200, 3), dtype=np.uint8)
    write_point_cloud(path, PointCloud(points, colors, (10, 20)), encoding)
    return path


def pclzf_files(tmp_path):
    """A 3x2 depth16 PCLZF image in uncompressed-LZF form and its XML, as PCL writes them."""
    pixels = np.arange(1, 7, dtype="<u2").tobytes()
    literal = bytes([len(pixels) - 1]) + pixels  # one LZF literal run
    header = struct.pack("<5sII16sII", b"PCLZF", 3, 2, b"depth16".ljust(16), len(literal),
                         len(pixels))
    depth = tmp_path / "f_depth.pclzf"
    depth.write_bytes(header + literal)
    xml = tmp_path / "f.xml"
    xml.write_text('<?xml version="1.0"?>\n<rgb><focal_length_x>5</focal_length_x></rgb>\n'
                   "<depth><focal_length_x>5</focal_length_x><focal_length_y>5</focal_length_y>"
                   "<principal_point_x>1</principal_point_x><principal_point_y>1</principal_point_y>"
                   "<z_multiplication_factor>0.001</z_multiplication_factor></depth>\n")
    return depth, xml


def test_pclzf_fixture_is_valid(tmp_path):
    depth, xml = pclzf_files(tmp_path)
    values, intrinsics = read_pclzf_depth(depth, xml)
    np.testing.assert_allclose(values, np.arange(1, 7).reshape(2, 3) * 0.001, rtol=1e-6)
    assert intrinsics.shape == (2, 3) and intrinsics.fx == 5.0


READERS = {
    ".depth.png": read_depth,
    ".depth.npy": read_depth,
    ".camera.json": read_camera,
    ".color.png": read_color,
    ".color.jpg": read_color,
    ".pcd": read_point_cloud,
    ".ply": read_point_cloud,
    "_depth.pclzf": lambda p: read_pclzf_depth(p, p),
    "_rgb.pclzf": read_pclzf_color,
}


@pytest.mark.parametrize("suffix", READERS)
def test_missing_file(tmp_path, suffix):
    path = tmp_path / f"absent{suffix}"
    with raises_naming(path, "cannot read file"):
        READERS[suffix](path)


@pytest.mark.parametrize("suffix", READERS)
def test_empty_file(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.touch()
    with raises_naming(path, "empty"):
        READERS[suffix](path)


@pytest.mark.parametrize("suffix", [".depth.png", ".npy", ".pcd", ".ply", "_depth.pclzf"])
def test_missing_file_given_to_load_frame(tmp_path, suffix):
    camera = tmp_path / "present.camera.json"
    camera.write_text(CAMERA_JSON)
    _, xml = pclzf_files(tmp_path)
    path = tmp_path / f"absent{suffix}"
    with raises_naming(path, "cannot read file"):
        load_frame(path, camera_path=xml if suffix.endswith("pclzf") else camera)


def test_truncated_png(tmp_path):
    path = depth_png(tmp_path / "cut.depth.png", (60, 80))
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with raises_naming(path, "corrupt or truncated"):
        read_depth(path)
    with raises_naming(path, "corrupt or truncated"):
        read_color(path)


def test_eight_bit_png_as_depth(tmp_path):
    path = tmp_path / "eight.depth.png"
    cv2.imwrite(str(path), np.full((6, 8), 100, dtype=np.uint8))
    with raises_naming(path, "8-bit 1-channel.*16-bit single-channel"):
        read_depth(path)


def test_colour_png_as_depth(tmp_path):
    path = tmp_path / "colour.depth.png"
    cv2.imwrite(str(path), np.full((6, 8, 3), 1000, dtype=np.uint16))
    with raises_naming(path, "16-bit 3-channel"):
        read_depth(path)


def test_depth_size_mismatch(tmp_path):
    path = depth_png(tmp_path / "small.depth.png", (5, 8))
    with raises_naming(path, "8x5 but the camera is 8x6"):
        read_depth(path, CAMERA)


def test_colour_size_mismatch(tmp_path):
    path = tmp_path / "big.color.png"
    write_color(path, np.zeros((7, 8, 3), dtype=np.uint8))
    with raises_naming(path, "8x7 but depth is 8x6"):
        read_color(path, (6, 8))


def test_colour_size_mismatch_through_load_frame(tmp_path):
    depth = depth_png(tmp_path / "s.depth.png")
    (tmp_path / "s.camera.json").write_text(CAMERA_JSON)
    write_color(tmp_path / "s.color.png", np.zeros((3, 4, 3), dtype=np.uint8))
    with pytest.raises(InputError, match=r"s\.color\.png.*4x3 but depth is 8x6"):
        load_frame(depth)


@pytest.mark.parametrize("text, match", [
    ('{"width": 8, "height": 6, "fx": 10, "fy": 10, "cx": 4}', "lacks field.*cy"),
    ('{"width": 8, "height": 6, "fx": NaN, "fy": 10, "cx": 4, "cy": 3}', "'fx' is not finite"),
    ('{"width": 8, "height": 6, "fx": 10, "fy": Infinity, "cx": 4, "cy": 3}', "'fy' is not fin"),
    ('{"width": 8, "height": 6, "fx": 10, "fy": 10, "cx": 4, "cy": 3, "depth_scale": -1}',
     "depth_scale must be positive"),
    ('{"width": 8, "height": 6, "fx": 10, "fy": 10, "cx": 4, "cy": 3, "gravity": [0, NaN, 1]}',
     "gravity.*not finite"),
    ('{"width": 8, "height": 6, "fx": 10,', "invalid JSON at line 1"),
    ("[1, 2]", "must be an object"),
    ("\xff\xfe", "not a UTF-8"),
])
def test_bad_camera_json(tmp_path, text, match):
    path = tmp_path / "bad.camera.json"
    path.write_bytes(text.encode("latin-1"))
    with raises_naming(path, match):
        read_camera(path)


@pytest.mark.parametrize("array, match", [
    (np.ones((6, 8), dtype=np.uint16), "uint16; float32 metres"),
    (np.ones((6, 8, 1), dtype=np.float32), "2-D array"),
    (np.ones((0, 8), dtype=np.float32), "2-D array"),
    (np.array([{"a": 1}], dtype=object), "allow_pickle=False"),
])
def test_bad_depth_npy(tmp_path, array, match):
    path = tmp_path / "bad.depth.npy"
    np.save(path, array, allow_pickle=True)
    with raises_naming(path, match):
        read_depth(path)


def test_truncated_and_garbage_npy(tmp_path):
    path = tmp_path / "cut.npy"
    np.save(path, np.ones((60, 80), dtype=np.float32))
    path.write_bytes(path.read_bytes()[:1000])
    with raises_naming(path, "not a readable .npy"):
        read_depth(path)
    path.write_bytes(b"not numpy at all")
    with raises_naming(path, "not a readable .npy"):
        read_depth(path)


def test_unsupported_suffixes(tmp_path):
    for read, name in ((read_depth, "d.tiff"), (read_point_cloud, "c.xyz"), (load_frame, "f.bin")):
        path = tmp_path / name
        path.write_bytes(b"x")
        with raises_naming(path, "unsupported"):
            read(path)


@pytest.mark.parametrize("encoding", ["ascii", "binary", "binary_compressed"])
def test_truncated_pcd(tmp_path, encoding):
    path = cloud_file(tmp_path / f"cut_{encoding}.pcd", encoding)
    data = path.read_bytes()
    header_end = data.index(b"DATA") + len(f"DATA {encoding}\n")
    # ASCII loses a whole point when its last line loses a column; binary ones at any byte.
    last = data.rindex(b" ") if encoding == "ascii" else len(data) - 1
    for cut in (header_end - 30, header_end + 3, (header_end + len(data)) // 2, last):
        path.write_bytes(data[:cut])
        with raises_naming(path):
            read_point_cloud(path)


def test_garbage_pcd_bytes(tmp_path):
    rng = np.random.default_rng(1)
    path = cloud_file(tmp_path / "noise.pcd", "binary_compressed")
    data = bytearray(path.read_bytes())
    start = data.index(b"DATA") + len(b"DATA binary_compressed\n")
    for _ in range(10):
        noisy = data.copy()
        noisy[start:] = rng.integers(0, 256, len(data) - start, dtype=np.uint8).tobytes()
        path.write_bytes(bytes(noisy))
        with raises_naming(path):
            read_point_cloud(path)
    path.write_bytes(rng.integers(0, 256, 500, dtype=np.uint8).tobytes())
    with raises_naming(path, "not a readable PCD"):
        read_point_cloud(path)


def test_pcd_without_xyz(tmp_path):
    path = tmp_path / "i.pcd"
    path.write_text("VERSION .7\nFIELDS intensity\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 1\nHEIGHT 1\n"
                    "POINTS 1\nDATA ascii\n1.0\n")
    with raises_naming(path, "x y z are required"):
        read_point_cloud(path)


@pytest.mark.parametrize("encoding", ["ascii", "binary"])
def test_truncated_ply(tmp_path, encoding):
    path = cloud_file(tmp_path / f"cut_{encoding}.ply", encoding)
    path.write_bytes(path.read_bytes()[:-40])
    with raises_naming(path, "not a readable PLY"):
        read_point_cloud(path)


def test_ply_without_vertices(tmp_path):
    path = tmp_path / "faces.ply"
    path.write_text("ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int "
                    "vertex_indices\nend_header\n")
    with raises_naming(path, "no vertex element"):
        read_point_cloud(path)


def test_bad_pclzf_files(tmp_path):
    depth, xml = pclzf_files(tmp_path)
    data = depth.read_bytes()
    depth.write_bytes(data[:-3])
    with raises_naming(depth, "truncated"):
        read_pclzf_depth(depth, xml)
    depth.write_bytes(b"PCLZX" + data[5:])
    with raises_naming(depth, "no 'PCLZF' header"):
        read_pclzf_depth(depth, xml)
    depth.write_bytes(data[:37] + bytes([200]) + data[38:])  # literal run past the end
    with raises_naming(depth, "corrupt LZF"):
        read_pclzf_depth(depth, xml)
    depth.write_bytes(data)
    with raises_naming(depth, "holds 'depth16', expected 'rgb24'"):
        read_pclzf_color(depth)


@pytest.mark.parametrize("old, new, match", [
    ("<principal_point_y>1</principal_point_y>", "", "lacks depth/principal_point_y"),
    ("<focal_length_y>5</focal_length_y>", "<focal_length_y>five</focal_length_y>",
     "not a number"),
    ("<focal_length_y>5</focal_length_y>", "<focal_length_y>nan</focal_length_y>",
     "'fy' is not finite"),
    ("</depth>", "", "invalid XML"),
])
def test_bad_pclzf_xml(tmp_path, old, new, match):
    depth, xml = pclzf_files(tmp_path)
    xml.write_text(xml.read_text().replace(old, new))
    with raises_naming(xml, match):
        read_pclzf_depth(depth, xml)


def test_png_depth_without_camera_file(tmp_path):
    path = depth_png(tmp_path / "scene_0007.depth.png")
    with pytest.raises(InputError, match=r"scene_0007\.depth\.png.*scene_0007\.camera\.json"):
        load_frame(path)


def test_write_errors(tmp_path):
    missing_dir = tmp_path / "no" / "such"
    with raises_naming(missing_dir / "c.json", "cannot write"):
        write_camera(missing_dir / "c.json", CAMERA)
    with raises_naming(tmp_path / "d.jpg", r"\*\.png"):
        write_depth_png(tmp_path / "d.jpg", np.ones((2, 2)))
    with raises_naming(tmp_path / "c.bmp", "not '.bmp'"):
        write_color(tmp_path / "c.bmp", np.zeros((2, 2, 3), dtype=np.uint8))
    with raises_naming(tmp_path / "c.ply", "binary_compressed"):
        write_point_cloud(tmp_path / "c.ply", PointCloud(np.zeros((1, 3))), "binary_compressed")
