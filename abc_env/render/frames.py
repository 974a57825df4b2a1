"""Frames of the environment with pygame: ``rgb_array`` images and the ``human`` window.

The world is drawn with y pointing up (headings turn counter-clockwise), obstacles
grey, each robot a coloured disc with a trail of where it has been and a cross on its
goal; parked robots are drawn hollow.
"""

from __future__ import annotations

import os

import numpy as np

from abc_env.scenarios.scenario import Scenario
from abc_env.world.view import WorldView

__all__ = ["FrameRenderer", "robot_colours"]


def robot_colours(n: int) -> np.ndarray:
    """(n, 3) uint8 distinct colours (the tab10 cycle, then its darker shades)."""
    tab10 = np.array(
        [
            (31, 119, 180),
            (255, 127, 14),
            (44, 160, 44),
            (214, 39, 40),
            (148, 103, 189),
            (140, 86, 75),
            (227, 119, 194),
            (127, 127, 127),
            (188, 189, 34),
            (23, 190, 207),
        ]
    )
    shade = 1.0 - 0.35 * (np.arange(n) // len(tab10) % 2)
    return (tab10[np.arange(n) % len(tab10)] * shade[:, None]).astype(np.uint8)


class FrameRenderer:
    """Draws world views of one scenario.

    Args:
        scenario: the scenario whose world is drawn.
        scale: pixels per world unit.
        human: open a window and show each frame in it (else draw off screen).
        fps: frame rate of the window, frames per second.

    Raises:
        ImportError: when pygame (the ``viz`` extra) is not installed.
    """

    def __init__(
        self, scenario: Scenario, scale: float = 1.0, human: bool = False, fps: int = 10
    ) -> None:
        try:
            import pygame
        except ImportError as error:  # pragma: no cover - depends on the install
            raise ImportError("rendering needs pygame: pip install 'abc_env[viz]'") from error
        self._pygame = pygame
        self.scenario = scenario
        self.scale = float(scale)
        self.size = (max(1, round(scenario.width * scale)), max(1, round(scenario.height * scale)))
        self.human = human
        self.fps = fps
        self._colours = robot_colours(scenario.n_robots)
        self._trail: list[np.ndarray] = []
        self._window = None
        self._clock = None
        if human:
            os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
            pygame.display.init()
            self._window = pygame.display.set_mode(self.size)
            pygame.display.set_caption(f"abc_env: {scenario.name}")
            self._clock = pygame.time.Clock()
        self._surface = pygame.Surface(self.size)

    def _to_pixels(self, points: np.ndarray) -> list[tuple[float, float]]:
        points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        x = points[:, 0] * self.scale
        y = (self.scenario.height - points[:, 1]) * self.scale
        return list(zip(x.tolist(), y.tolist(), strict=True))

    def draw(self, view: WorldView) -> np.ndarray | None:
        """Draw ``view``; return (H, W, 3) uint8 off screen, None in a window."""
        pygame = self._pygame
        if view.step == 0 or not self._trail:
            self._trail = []
        self._trail.append(np.array(view.positions))
        surface = self._surface
        surface.fill((255, 255, 255))
        for polygon in view.obstacles:
            pygame.draw.polygon(surface, (150, 150, 150), self._to_pixels(polygon))
            pygame.draw.polygon(surface, (60, 60, 60), self._to_pixels(polygon), width=1)
        radius = max(1, round(view.radius * self.scale))
        trail = np.stack(self._trail)  # (T, n, 2)
        for i, colour in enumerate(self._colours.tolist()):
            gx, gy = self._to_pixels(view.goals[i])[0]
            arm = max(2, radius // 2 + 1)
            pygame.draw.line(surface, colour, (gx - arm, gy - arm), (gx + arm, gy + arm), 2)
            pygame.draw.line(surface, colour, (gx - arm, gy + arm), (gx + arm, gy - arm), 2)
            if len(trail) > 1:
                pygame.draw.lines(surface, colour, False, self._to_pixels(trail[:, i]), 1)
            centre = self._to_pixels(view.positions[i])[0]
            pygame.draw.circle(surface, colour, centre, radius, width=2 if view.arrived[i] else 0)
        if self.human:
            if self._window is None or self._clock is None:
                raise RuntimeError("draw: the window was closed (close() was called)")
            self._window.blit(surface, (0, 0))
            pygame.event.pump()
            pygame.display.flip()
            self._clock.tick(self.fps)
            return None
        return np.ascontiguousarray(np.transpose(pygame.surfarray.array3d(surface), (1, 0, 2)))

    def close(self) -> None:
        """Close the window, if one is open."""
        if self._window is not None:
            self._pygame.display.quit()
            self._window = None
