<?xml version="1.0"?>
<!-- A checkerboard plane to the horizon (issue 17): 400 × 400 units, checks of one unit,
     lit by a directional light so that only the texture varies over the floor. -->
<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="0, 1, 0" target="0, 0.6, -10" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm">
            <integer name="width" value="192"/>
            <integer name="height" value="108"/>
            <rfilter type="box"/>
        </film>
        <sampler type="stratified"><integer name="sample_count" value="64"/></sampler>
    </sensor>
    <emitter type="directional">
        <vector name="direction" value="0.3, -1, -0.4"/>
        <rgb name="irradiance" value="3, 3, 3"/>
    </emitter>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="200"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.8, 0.8, 0.8"/>
                <rgb name="color1" value="0.1, 0.1, 0.1"/>
                <transform name="to_uv">
                    <scale value="200"/>
                </transform>
            </texture>
        </bsdf>
    </shape>
</scene>
