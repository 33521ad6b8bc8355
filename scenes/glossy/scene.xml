<?xml version="1.0" encoding="utf-8"?>
<!-- glossy: the box_in_box room with a glossy (Beckmann, alpha 0.1) floor and a mirror on the back wall;
     interreflection, max_depth 3 = bundletrace max_bounces 2 (issue 5) -->
<scene version="3.0.0">
    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="65"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="1.6, 1.6, 1.9" target="0.1, 0.5, -0.3" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="16"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="256"/>
            <integer name="height" value="256"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="obj">
        <string name="filename" value="meshes/room_grey.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.7"/>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/room_red.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.25, 0.2"/>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/inner_box.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.65, 0.75"/>
        </bsdf>
    </shape>

    <shape type="obj">
        <string name="filename" value="meshes/glossy_floor.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="roughconductor">
            <string name="material" value="none"/>
            <string name="distribution" value="beckmann"/>
            <float name="alpha" value="0.1"/>
            <rgb name="specular_reflectance" value="0.8, 0.8, 0.8"/>
        </bsdf>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/mirror.obj"/>
        <boolean name="face_normals" value="true"/>
        <bsdf type="conductor">
            <string name="material" value="none"/>
            <rgb name="specular_reflectance" value="0.9, 0.9, 0.9"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="-1" y="2.5" z="0.8"/>
        <float name="radius" value="0.2"/>
        <emitter type="area">
            <rgb name="radiance" value="130, 130, 130"/>
        </emitter>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0, 0, 0"/>
        </bsdf>
    </shape>
</scene>
