// The parts of Babylon.js that index.html uses, bundled by check.mjs (with esbuild) into the
// one module the page imports: Babylon's ES packages are some 3,400 small modules, which a
// browser would fetch one by one.
export { Engine } from '@babylonjs/core/Engines/engine.js';
export { Scene } from '@babylonjs/core/scene.js';
export { AppendSceneAsync } from '@babylonjs/core/Loading/sceneLoader.js';
export { Constants } from '@babylonjs/core/Engines/constants.js';
export { VertexBuffer } from '@babylonjs/core/Buffers/buffer.js';
export { Color3, Color4 } from '@babylonjs/core/Maths/math.color.js';
export { Matrix, Vector2, Vector3 } from '@babylonjs/core/Maths/math.vector.js';
export { Mesh } from '@babylonjs/core/Meshes/mesh.js';
export { CreatePlane } from '@babylonjs/core/Meshes/Builders/planeBuilder.js';
export { CreateLines } from '@babylonjs/core/Meshes/Builders/linesBuilder.js';
export { MorphTargetManager } from '@babylonjs/core/Morph/morphTargetManager.js';
export { AnimationKeyInterpolation } from '@babylonjs/core/Animations/animationKey.js';
export { ShaderMaterial } from '@babylonjs/core/Materials/shaderMaterial.js';
export { StandardMaterial } from '@babylonjs/core/Materials/standardMaterial.js';
export { RenderTargetTexture } from '@babylonjs/core/Materials/Textures/renderTargetTexture.js';
export { Camera } from '@babylonjs/core/Cameras/camera.js';
export { UniversalCamera } from '@babylonjs/core/Cameras/universalCamera.js';
export { HemisphericLight } from '@babylonjs/core/Lights/hemisphericLight.js';
export { DirectionalLight } from '@babylonjs/core/Lights/directionalLight.js';
// Side effects: animation groups playing on the scene, the loading screen, PBR materials, the glTF 2.0 loader
// with its extensions.
import '@babylonjs/core/Animations/animatable.js';
import '@babylonjs/core/Loading/loadingScreen.js';
import '@babylonjs/core/Materials/PBR/pbrMaterial.js';
import '@babylonjs/loaders/glTF/glTFFileLoader.js';
import '@babylonjs/loaders/glTF/2.0/index.js';
// The shader includes that the readback shader uses (Babylon's own materials import theirs).
import '@babylonjs/core/Shaders/ShadersInclude/morphTargetsVertexGlobalDeclaration.js';
import '@babylonjs/core/Shaders/ShadersInclude/morphTargetsVertexDeclaration.js';
import '@babylonjs/core/Shaders/ShadersInclude/morphTargetsVertexGlobal.js';
import '@babylonjs/core/Shaders/ShadersInclude/morphTargetsVertex.js';
