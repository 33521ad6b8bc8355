"""Writes scenes/textures/textured.gltf (issue 17): a floor with an embedded base-colour
texture (nearest sampler, KHR_texture_transform), a diffuse block with a bilinear texture, and
a Beckmann (metallic) block with a base-colour and a metallic-roughness texture; a sphere light
(KHR_lights_punctual with extras.radius) and a camera. Python standard library only."""
import base64, json, math, os, struct, zlib

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, '..', 'scenes', 'textures', 'textured.gltf')


def png(w, h, pixel):
    raw = b''.join(b'\0' + bytes(c for x in range(w) for c in pixel(x, y)) for y in range(h))
    def chunk(t, d):
        return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 2, 0, 0, 0))
            + chunk(b'IDAT', zlib.compress(raw, 9)) + chunk(b'IEND', b''))


tiles = png(16, 16, lambda x, y: (230, 200, 60) if (x // 4 + y // 4) % 2 == 0 else (40, 70, 160))
ramp = png(32, 8, lambda x, y: (x * 8, 255 - x * 8, 120 if y < 4 else 20))
rough = png(8, 8, lambda x, y: (0, 40 + 25 * x, 255))   # G: roughness 0.16 .. 0.84

bin_ = bytearray()
views, accessors = [], []


def add(data, target=None):
    while len(bin_) % 4:
        bin_.append(0)
    off = len(bin_)
    bin_.extend(data)
    v = {'buffer': 0, 'byteOffset': off, 'byteLength': len(data)}
    if target:
        v['target'] = target
    views.append(v)
    return len(views) - 1


def accessor(values, comps, ctype, typ, target, minmax=False):
    fmt = {5126: 'f', 5125: 'I'}[ctype]
    data = b''.join(struct.pack('<' + fmt * comps, *v) if comps > 1 else struct.pack('<' + fmt, v) for v in values)
    a = {'bufferView': add(data, target), 'componentType': ctype, 'count': len(values), 'type': typ}
    if minmax:
        a['min'] = [min(v[i] for v in values) for i in range(comps)]
        a['max'] = [max(v[i] for v in values) for i in range(comps)]
    accessors.append(a)
    return len(accessors) - 1


def box(x0, y0, z0, x1, y1, z1):
    """24 vertices (4 per face, outward counter-clockwise), uv (0,0)-(1,1) per face."""
    P, N, T, I = [], [], [], []
    faces = [((0, 0, 1), [(x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]),
             ((0, 0, -1), [(x1, y0, z0), (x0, y0, z0), (x0, y1, z0), (x1, y1, z0)]),
             ((1, 0, 0), [(x1, y0, z1), (x1, y0, z0), (x1, y1, z0), (x1, y1, z1)]),
             ((-1, 0, 0), [(x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0)]),
             ((0, 1, 0), [(x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (x0, y1, z0)]),
             ((0, -1, 0), [(x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1)])]
    for n, quad in faces:
        b = len(P)
        P += quad
        N += [n] * 4
        T += [(0, 1), (1, 1), (1, 0), (0, 0)]
        I += [b, b + 1, b + 2, b, b + 2, b + 3]
    return P, N, T, I


meshes = []


def mesh(P, N, T, I, material):
    attrs = {'POSITION': accessor(P, 3, 5126, 'VEC3', 34962, True),
             'NORMAL': accessor(N, 3, 5126, 'VEC3', 34962),
             'TEXCOORD_0': accessor(T, 2, 5126, 'VEC2', 34962)}
    idx = accessor(I, 1, 5125, 'SCALAR', 34963)
    meshes.append({'primitives': [{'attributes': attrs, 'indices': idx, 'material': material}]})
    return len(meshes) - 1


floor = mesh([(-3, 0, 3), (3, 0, 3), (3, 0, -3), (-3, 0, -3)], [(0, 1, 0)] * 4,
             [(0, 1), (1, 1), (1, 0), (0, 0)], [0, 1, 2, 0, 2, 3], 0)
block = mesh(*box(-1.6, 0, -0.8, -0.4, 1.0, 0.4), 1)
metal = mesh(*box(0.3, 0, -0.5, 1.5, 0.7, 0.7), 2)

images = [{'bufferView': add(tiles), 'mimeType': 'image/png'},
          {'uri': 'data:image/png;base64,' + base64.b64encode(ramp).decode(), 'mimeType': 'image/png'},
          {'bufferView': add(rough), 'mimeType': 'image/png'}]
gltf = {
    'asset': {'version': '2.0', 'generator': 'bench/make_textured_gltf.py'},
    'extensionsUsed': ['KHR_lights_punctual', 'KHR_texture_transform'],
    'extensions': {'KHR_lights_punctual': {'lights': [
        {'type': 'point', 'color': [1, 1, 1], 'intensity': 40.0, 'extras': {'radius': 0.35}}]}},
    'samplers': [{'magFilter': 9728, 'minFilter': 9728, 'wrapS': 10497, 'wrapT': 10497},
                 {'magFilter': 9729, 'minFilter': 9729, 'wrapS': 33071, 'wrapT': 33648}],
    'images': images,
    'textures': [{'source': 0, 'sampler': 0}, {'source': 1, 'sampler': 1}, {'source': 2, 'sampler': 1}],
    'materials': [
        {'name': 'tiles', 'pbrMetallicRoughness': {
            'baseColorTexture': {'index': 0, 'extensions': {'KHR_texture_transform': {
                'scale': [3, 3], 'rotation': 0.3, 'offset': [0.1, 0.0]}}},
            'metallicFactor': 0.0}},
        {'name': 'ramp', 'pbrMetallicRoughness': {'baseColorTexture': {'index': 1},
                                                  'baseColorFactor': [0.9, 0.9, 0.9, 1], 'metallicFactor': 0.0}},
        {'name': 'brushed', 'pbrMetallicRoughness': {
            'baseColorTexture': {'index': 1}, 'metallicFactor': 1.0, 'roughnessFactor': 1.0,
            'metallicRoughnessTexture': {'index': 2}}}],
    'meshes': meshes,
    'cameras': [{'type': 'perspective', 'perspective': {'yfov': 0.8, 'aspectRatio': 4 / 3, 'znear': 0.1}}],
    'nodes': [{'mesh': floor}, {'mesh': block}, {'mesh': metal},
              {'camera': 0, 'translation': [0, 2.4, 5.2], 'rotation': [-math.sin(0.2), 0, 0, math.cos(0.2)]},
              {'extensions': {'KHR_lights_punctual': {'light': 0}}, 'translation': [1.2, 3.2, 2.0]}],
    'scenes': [{'nodes': [0, 1, 2, 3, 4]}],
    'scene': 0,
    'buffers': [{'byteLength': len(bin_), 'uri': 'data:application/octet-stream;base64,'
                 + base64.b64encode(bytes(bin_)).decode()}],
    'bufferViews': views,
    'accessors': accessors,
}
with open(OUT, 'w') as f:
    json.dump(gltf, f, indent=1)
print('wrote', OUT, os.path.getsize(OUT), 'bytes')
