<?xml version="1.0"?>
<!-- Textures as Mitsuba 3 reads them (issue 17): a bitmap floor (bilinear, scaled by to_uv),
     a checkerboard box from an OBJ with vt (nearest), a bitmap back wall (nearest, mirrored
     wrap, rotated by to_uv), a rough conductor whose specular reflectance is a checkerboard,
     a Mitsuba `cube` with its own texture coordinates; one sphere light. -->
<scene version="3.0.0">
    <integrator type="path"><integer name="max_depth" value="2"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="0, 2.2, 5.5" target="0, 0.6, 0" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm">
            <integer name="width" value="160"/>
            <integer name="height" value="120"/>
            <rfilter type="box"/>
        </film>
        <sampler type="stratified"><integer name="sample_count" value="64"/></sampler>
    </sensor>
    <texture type="bitmap" id="stripes">
        <string name="filename" value="stripes.png"/>
        <transform name="to_uv"><scale x="3" y="2"/></transform>
    </texture>
    <shape type="sphere">
        <point name="center" x="1.5" y="3.5" z="2"/>
        <float name="radius" value="0.4"/>
        <emitter type="area"><rgb name="radiance" value="30, 30, 30"/></emitter>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="3"/>
        </transform>
        <bsdf type="diffuse">
            <ref name="reflectance" id="stripes"/>
        </bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="3" y="1.5"/>
            <translate y="1.5" z="-2"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="stripes.png"/>
                <string name="filter_type" value="nearest"/>
                <string name="wrap_mode" value="mirror"/>
                <transform name="to_uv"><rotate z="1" angle="30"/><scale value="1.5"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="box.obj"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <rotate y="1" angle="25"/>
            <translate x="-1.2" z="-0.3"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="checkerboard" name="reflectance">
                <rgb name="color0" value="0.9, 0.2, 0.1"/>
                <rgb name="color1" value="0.1, 0.3, 0.8"/>
                <transform name="to_uv"><scale value="4"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="box.obj"/>
        <boolean name="face_normals" value="true"/>
        <transform name="to_world">
            <scale x="0.8" y="0.6" z="0.8"/>
            <translate x="0.7" z="0.3"/>
        </transform>
        <bsdf type="roughconductor">
            <float name="alpha" value="0.25"/>
            <texture type="checkerboard" name="specular_reflectance">
                <rgb name="color0" value="0.9, 0.9, 0.9"/>
                <rgb name="color1" value="0.3, 0.2, 0.05"/>
                <transform name="to_uv"><scale value="3"/></transform>
            </texture>
        </bsdf>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="35"/>
            <translate x="-0.1" y="0.3" z="1.3"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="stripes.png"/>
                <string name="filter_type" value="nearest"/>
            </texture>
        </bsdf>
    </shape>
</scene>
