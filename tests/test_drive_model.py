"""The online drive model: fitted to some primitives driven under a fault, it predicts the others."""

from __future__ import annotations

import numpy as np
from adapt_helpers import COMMANDS, observed_library

from mplog.adapt.consistency import end_pose_error
from mplog.adapt.drive_model import NO_CAP, DriveModel, fit_drive_model
from mplog.adapt.verify import observed_primitive
from mplog.sim.faults import Faults


def _driven(library, faults: Faults, pre_roll: float = 0.6):
    """Each exemplar's commands driven under ``faults`` after a pre-roll at the same command, as observed."""
    from mplog.sim.dart_robot import SkidSteerSim

    sim = SkidSteerSim(library.robot, faults=faults)
    out = []
    for cluster in library:
        mp = cluster.exemplar
        sim.reset()
        sim.step(*mp.commands[0], pre_roll)
        start, poses = np.array(sim.pose), []
        for (v, w), dt in zip(mp.commands, mp.dt, strict=True):
            sim.step(float(v), float(w), float(dt))
            poses.append(sim.pose)
        out.append((mp, observed_primitive(mp.commands, mp.dt, start, np.array(poses))))
    return out


def test_the_healthy_model_changes_nothing() -> None:
    library = observed_library(COMMANDS[:3])
    exemplar = library.clusters[0].exemplar
    np.testing.assert_allclose(
        DriveModel((NO_CAP, NO_CAP), (1.0, 1.0), 1.3).predict(library.robot, exemplar), exemplar.path, atol=1e-12
    )


def test_fitted_to_half_the_primitives_under_a_cap_it_predicts_the_other_half() -> None:
    library = observed_library()
    pairs = _driven(library, Faults(left_speed_cap=3.0))
    fitted, held_out = pairs[0::2], pairs[1::2]
    model = fit_drive_model(library.robot, fitted)
    assert 2.5 < model.caps[0] < 3.5 and model.caps[1] > 6.0  # the left side capped, the right free
    before = [end_pose_error(e.end_pose, o.end_pose)[0] for e, o in held_out]
    after = [end_pose_error(model.predict(library.robot, e)[-1], o.end_pose)[0] for e, o in held_out]
    assert max(before) > 0.15  # the fault bends the unseen primitives well beyond CCDMP's 0.09 m
    assert np.median(after) < 0.5 * np.median(before) and max(after) < 0.09
