<scene version="3.0.0">

    <bsdf type="plastic" id="box">
        <rgb name="diffuse_reflectance" value="0.45, 0.30, 0.90"/>
    </bsdf>

    <bsdf type="plastic" id="white">
        <rgb name="diffuse_reflectance" value="0.885809, 0.698859, 0.666422"/>
        <string name="int_ior" value="bk7"/>
    </bsdf>

    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.570068, 0.0430135, 0.0443706"/>
    </bsdf>

    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.105421, 0.37798, 0.076425"/>
    </bsdf>

    <bsdf type="diffuse" id="light">
        <rgb name="reflectance" value="0.936461, 0.740433, 0.705267"/>
    </bsdf>

</scene>
