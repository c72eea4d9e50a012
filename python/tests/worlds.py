"""Scenario documents with obstacles shared by the plot and viewer tests."""


def world_2d(t_end, agents=3):
    """A box workspace with one obstacle of each 2D kind, a waypoint and visibility routing."""
    everyone = [{"start": [-16, 0], "goal": [16, 0], "waypoints": [[0, 8]]},
                {"start": [16, -8], "goal": [-16, -8]},
                {"start": [0, -10], "goal": [0, 10]}]
    return {"name": "world", "dimension": 2, "dt": 0.05, "t_end": t_end, "r": 0.5, "d_c": 1.2,
            "workspace": {"box": {"min": [-20, -12], "max": [20, 12]}},
            "obstacles": [{"polygon": [[-4, -3], [2, -6], [3, 2], [-2, 4]], "label": "rock"},
                          {"segment": [[10, -10], [10, -3]]},
                          {"circle": {"center": [-12, 6], "radius": 2.5}},
                          {"box": {"min": [11, 4], "max": [16, 9]}}],
            "routing": "visibility",
            "agents": everyone[:agents]}
