<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="2"/></integrator>
  <sensor type="perspective"><float name="fov" value="60"/><string name="fov_axis" value="x"/>
    <transform name="to_world"><lookat origin="0, 3.0, 2.5" target="0,0,0" up="0,1,0"/></transform>
    <sampler type="independent"><integer name="sample_count" value="64"/></sampler>
    <film type="hdrfilm"><integer name="width" value="256"/><integer name="height" value="256"/><rfilter type="box"/></film>
  </sensor>
  <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.5"/></bsdf>
  <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="-90"/><scale value="3"/></transform><ref id="grey"/></shape>
  <shape type="cube"><transform name="to_world"><scale x="0.4" y="0.001" z="0.4"/><translate y="0.8"/></transform><ref id="grey"/></shape>
  <emitter type="point"><point name="position" x="0.3" y="2.0" z="-0.2"/><rgb name="intensity" value="5"/></emitter>
  <emitter type="spot"><transform name="to_world"><lookat origin="-1.5, 2.5, 1.0" target="-1.0, 0, 0.5" up="0,0,1"/></transform>
    <rgb name="intensity" value="8, 6, 4"/><float name="cutoff_angle" value="30"/></emitter>
  <emitter type="directional"><vector name="direction" x="0.3" y="-1" z="0.2"/><rgb name="irradiance" value="0.3, 0.3, 0.4"/></emitter>
</scene>
