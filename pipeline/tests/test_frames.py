"""Frame ranges (OpenCue syntax), chunks and file-name frame patterns."""
import unittest

from vdbp_farm.frames import (FrameRangeError, chunks, format_frame_range, has_frame_pattern,
                              parse_frame_range, substitute_frame)


class FrameRangeTest(unittest.TestCase):
    def test_opencue_syntax(self):
        self.assertEqual(parse_frame_range("1-5"), [1, 2, 3, 4, 5])
        self.assertEqual(parse_frame_range("7"), [7])
        self.assertEqual(parse_frame_range("1-10x3"), [1, 4, 7, 10])
        self.assertEqual(parse_frame_range("1-10y3"), [2, 3, 5, 6, 8, 9])
        self.assertEqual(parse_frame_range("1-10:3"), [1, 4, 7, 10, 3, 5, 9, 2, 6, 8])
        self.assertEqual(parse_frame_range("1,5,10-12"), [1, 5, 10, 11, 12])
        self.assertEqual(parse_frame_range("5-3"), [5, 4, 3])
        self.assertEqual(parse_frame_range("-2-1"), [-2, -1, 0, 1])
        self.assertEqual(parse_frame_range("1-3,2-4"), [1, 2, 3, 4])  # each frame once
        self.assertEqual(len(parse_frame_range("1-100x2")), 50)

    def test_errors_name_the_item(self):
        for bad in ("", "1-", "a-b", "1-10x0", "1,,2", "1-10z2", "1-10:0", "1-2000000"):
            with self.assertRaises(FrameRangeError, msg=bad):
                parse_frame_range(bad)
        with self.assertRaisesRegex(FrameRangeError, "'x' is not"):
            parse_frame_range("1-3,x")

    def test_format_round_trips(self):
        for spec in ("1-60", "1,5,10-20", "1-99x2", "3,2,1", "1-2,4", "-3--1"):
            frames = parse_frame_range(spec)
            self.assertEqual(parse_frame_range(format_frame_range(frames)), frames, spec)
        self.assertEqual(format_frame_range([1, 2, 3, 10]), "1-3,10")
        self.assertEqual(format_frame_range([1, 3, 5, 7]), "1-7x2")

    def test_chunks(self):
        self.assertEqual(chunks(list(range(1, 8)), 3), [[1, 2, 3], [4, 5, 6], [7]])
        self.assertEqual(chunks([4], 10), [[4]])
        with self.assertRaises(FrameRangeError):
            chunks([1], 0)


class FramePatternTest(unittest.TestCase):
    def test_patterns_as_the_scene_loader(self):
        self.assertEqual(substitute_frame("a.####.exr", 7), "a.0007.exr")
        self.assertEqual(substitute_frame("a.#.exr", 12), "a.12.exr")
        self.assertEqual(substitute_frame("a.%04d.exr", 7), "a.0007.exr")
        self.assertEqual(substitute_frame("a.%d.exr", 7), "a.7.exr")
        self.assertEqual(substitute_frame("a.%3d.exr", 7), "a.  7.exr")
        self.assertEqual(substitute_frame("a.$F4.exr", 7), "a.0007.exr")
        self.assertEqual(substitute_frame("a.$F.exr", 7), "a.7.exr")
        self.assertEqual(substitute_frame("a.####.exr", 12345), "a.12345.exr")
        self.assertTrue(has_frame_pattern("x_$F4.exr"))
        self.assertFalse(has_frame_pattern("still.exr"))


if __name__ == "__main__":
    unittest.main()
