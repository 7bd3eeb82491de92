"""Replaying a learned controller for one episode, and writing it as a video.

Used by ``baselines.train --video`` (a GIF in the run folder and on TensorBoard) and by
``baselines.enjoy`` (``--video gait.gif`` or ``gait.mp4``), and the study's gallery of gaits
(animated WebP, :mod:`baselines.study.gallery`).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from modbot_gym.files import replacing, write_file

__all__ = [
    "VIDEO_SUFFIXES",
    "gif_bytes",
    "replay",
    "tensorboard_video",
    "webp_bytes",
    "write_video",
]

#: The video files :func:`write_video` writes.
VIDEO_SUFFIXES = (".gif", ".mp4", ".webp")
#: An animated WebP's quality (0 to 100) and effort (0 to 6): at 240 x 180 px a frame of a
#: gait is some 1.7 kB, its robot still sharp, and written in a few ms.
WEBP_QUALITY, WEBP_METHOD = 25, 4


def replay(
    model: Any, env: Any, *, render: bool = False
) -> tuple[dict[str, Any], list[np.ndarray]]:
    """One deterministic episode of ``model`` on ``env`` (a Gymnasium env).

    Returns the final ``info`` and, with ``render``, one RGB frame per control step
    (``env`` must then have ``render_mode="rgb_array"``).
    """
    obs, info = env.reset(seed=0)
    frames = [env.render()] if render else []
    state, start = None, np.ones(1, dtype=bool)
    while True:
        action, state = model.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.zeros(1, dtype=bool)
        obs, _, terminated, truncated, info = env.step(action)
        if render:
            frames.append(env.render())
        if terminated or truncated:
            return info, frames


def gif_bytes(frames: list[np.ndarray], fps: float) -> bytes:
    """The frames as an animated GIF."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    out = io.BytesIO()
    images[0].save(
        out, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
    )
    return out.getvalue()


def webp_bytes(frames: list[np.ndarray], fps: float) -> bytes:
    """The frames as an animated, lossy WebP that loops (Pillow): a small file for a page."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    out = io.BytesIO()
    images[0].save(out, format="WEBP", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, quality=WEBP_QUALITY,
                   method=WEBP_METHOD)  # fmt: skip
    return out.getvalue()


def write_video(frames: list[np.ndarray], path: str | Path, fps: float) -> Path:
    """Write ``.gif`` or ``.webp`` (Pillow) or ``.mp4`` (imageio's ffmpeg) by the file's
    suffix, whole or not at all and never through a link (:mod:`modbot_gym.files`).

    Raises:
        ValueError: another suffix.
        OSError: the file cannot be written (RefusedFileError: a link or a folder there).
    """
    path = Path(path)
    if path.suffix.lower() == ".gif":
        write_file(path, gif_bytes(frames, fps))
    elif path.suffix.lower() == ".webp":
        write_file(path, webp_bytes(frames, fps))
    elif path.suffix.lower() == ".mp4":
        import imageio.v2 as imageio

        with replacing(path) as partial:  # ffmpeg wants a file name
            # H.264 wants even sizes; macro_block_size=1 keeps the frames as they are.
            with imageio.get_writer(
                partial, fps=fps, codec="libx264", macro_block_size=1
            ) as writer:
                for frame in frames:
                    writer.append_data(frame)
    else:
        raise ValueError(f"video file must end in .gif, .mp4 or .webp, got {path.name!r}")
    return path


def tensorboard_video(
    writer: Any, tag: str, frames: list[np.ndarray], fps: float, step: int
) -> None:
    """Add the frames to a TensorBoard ``SummaryWriter`` as an animated image.

    TensorBoard shows an image summary holding a GIF as an animation, which is what
    ``SummaryWriter.add_video`` writes too, without needing moviepy.
    """
    from tensorboard.compat.proto.summary_pb2 import Summary

    height, width = frames[0].shape[:2]
    image = Summary.Image(
        height=height, width=width, colorspace=3, encoded_image_string=gif_bytes(frames, fps)
    )
    writer.file_writer.add_summary(Summary(value=[Summary.Value(tag=tag, image=image)]), step)
    writer.flush()
