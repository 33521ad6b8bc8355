<?xml version="1.0" encoding="utf-8"?>
<!-- small_light: a small, bright sphere light in view (radiance 200) above a floor and
     before a back wall; direct light only. The reference tracer's hardest pixels are on the
     light's silhouette (issue 13: its pixel sampling against Mitsuba's stratified sampler). -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="2"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 1, 4" target="0, 0.6, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="stratified">
            <integer name="sample_count" value="64"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/>
            <integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="3" y="3" z="1"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="3" y="3" z="1"/>
            <translate z="-1.5"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.5, 0.4"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.25" y="0.75" z="0"/>
        <float name="radius" value="0.2"/>
        <emitter type="area">
            <rgb name="radiance" value="200, 200, 200"/>
        </emitter>
    </shape>
</scene>
