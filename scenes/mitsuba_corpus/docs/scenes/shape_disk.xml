<scene version="2.0.0">
	<bsdf type="twosided" id="object_bsdf">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.4 0.6 0.7"/>
        </bsdf>
    </bsdf>

    <shape type="disk">
		<transform name="to_world">
			<translate x="0" y="0" z="1.0"/>
		</transform>
        <ref id="object_bsdf"/>
    </shape>

    <include filename="include/shape_scene.xml"/>
</scene>
