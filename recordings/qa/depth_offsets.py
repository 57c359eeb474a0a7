"""Why nngtl's workspace views are 3D views: two recordings that draw the
same square 300 times, once as 300 2D entities in a 2D view and once as 300
3D entities in a 3D view looking straight down.

The viewer gives every 2D entity of a view its own depth offset, which on
WebGL scales the entity's drawing about the view's centre (rerun-io/rerun#4787):
the 2D view shows 300 nested squares. 3D drawings get no depth offset: the
3D view shows one square. `check_geometry.sh` opens both in the web viewer on
WebGL and measures the pictures with `lines_up.py`.

    pip install rerun-sdk==0.36.3
    python3 recordings/qa/depth_offsets.py OUT_DIR   # OUT_DIR/squares-2d.rrd, squares-3d.rrd
"""

import math
import os
import sys

import rerun as rr
import rerun.blueprint as rrb

ENTITIES = 300
SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]


def main(out: str) -> None:
    os.makedirs(out, exist_ok=True)
    # The 3D camera as nngtl's blueprint places it: the square and a 4%
    # margin at the viewer's 55 degree field of view.
    height = (0.5 + 0.04) / math.tan(math.radians(55.0) / 2)
    for kind in ("2d", "3d"):
        rec = rr.RecordingStream("nngtl-depth-offsets", recording_id=kind)
        rec.save(os.path.join(out, f"squares-{kind}.rrd"))
        rec.set_time("iteration", sequence=0)
        for i in range(ENTITIES):
            color = [int(255 * i / ENTITIES), 0, 255 - int(255 * i / ENTITIES)]
            if kind == "3d":
                strip = [[x - 0.5, y - 0.5, 0.0] for x, y in SQUARE]
                rec.log(f"world/e{i}", rr.LineStrips3D([strip], colors=[color], radii=[-1.0]))
            else:
                rec.log(f"world/e{i}", rr.LineStrips2D([SQUARE], colors=[color], radii=[-1.0]))
        if kind == "3d":
            view = rrb.Spatial3DView(
                origin="/",
                name="3D: 300 entities",
                eye_controls=rrb.EyeControls3D(
                    position=[0.0, 0.0, height], look_target=[0.0, 0.0, 0.0], eye_up=[0.0, 1.0, 0.0]
                ),
                line_grid=rrb.LineGrid3D(visible=False),
                background=rrb.Background(color=[255, 255, 255]),
            )
        else:
            view = rrb.Spatial2DView(origin="/", name="2D: 300 entities")
        rec.send_blueprint(rrb.Blueprint(view, collapse_panels=True))
        rec.flush()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "qa-out")
