"""Pieces of Mitsuba 3 scene files shared by the scene generators in bench/ (standard library
only: the generators run without the benchmark environment)."""


def sensor(fov, origin, target):
    """A perspective sensor at `origin` looking at `target` (strings "x, y, z"), horizontal
    field of view `fov` degrees, a 256² hdrfilm with a box filter (what bundletrace renders) and
    64 samples per pixel; indented to sit inside <scene>."""
    return f"""    <sensor type="perspective">
        <float name="fov" value="{fov}"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="{origin}" target="{target}" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="64"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="256"/>
            <integer name="height" value="256"/>
            <rfilter type="box"/>
        </film>
    </sensor>"""
