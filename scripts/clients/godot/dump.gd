# Godot 3 run-time script of scripts/clients/godot/godot_check.py:
#   godot3-server --path PROJECT -s res://pagecurl_dump.gd
# For every job of res://pagecurl_jobs.json it loads the imported scene, records
# what the importer made of it (the node tree, each mesh's surfaces with their
# base and blend-shape vertex arrays as Godot keeps them, the materials, every
# animation's tracks and their keys), then plays each clip asked for on a fresh
# instance of the scene: AnimationPlayer.seek(t, true) at each time given, and
# after each seek every MeshInstance's global transform and blend-shape values.
# It writes JOB.json (the record; offsets into JOB.bin) and JOB.bin (float32 and
# int32, little-endian). It shows nothing itself: the launcher composes the
# vertices as Godot's renderer does and writes the .shown dumps.
extends SceneTree

const JOBS = "res://pagecurl_jobs.json"

var blob = null
var blob_at = 0


func _init():
	var f = File.new()
	if f.open(JOBS, File.READ) != OK:
		printerr("pagecurl-dump: cannot read ", JOBS)
		quit()
		return
	var jobs = parse_json(f.get_as_text())
	f.close()
	for job in jobs["jobs"]:
		print("pagecurl-dump: begin ", job["res"])
		var ok = run_job(job)
		print("pagecurl-dump: end ", job["res"], " ", "ok" if ok else "failed")
	quit()


# Raw bytes of a Pool*Array (var2bytes puts a type and a count before them).
func put_pool(pool):
	var at = blob_at
	if pool.size() == 0:
		return at
	var bytes = var2bytes(pool)
	bytes = bytes.subarray(8, bytes.size() - 1)
	blob.store_buffer(bytes)
	blob_at += bytes.size()
	return at


func transform_list(t):
	return [t.basis.x.x, t.basis.x.y, t.basis.x.z, t.basis.y.x, t.basis.y.y, t.basis.y.z,
			t.basis.z.x, t.basis.z.y, t.basis.z.z, t.origin.x, t.origin.y, t.origin.z]


func material_record(m):
	if m == null:
		return null
	return {"name": m.resource_name, "path": m.resource_path, "class": m.get_class(),
			"albedo_texture": (m.albedo_texture.resource_path if m is SpatialMaterial and m.albedo_texture != null else null)}


func walk(node, root, parent, nodes, instances):
	var index = nodes.size()
	var rec = {"name": node.name, "class": node.get_class(), "path": str(root.get_path_to(node)),
			"parent": parent, "children": []}
	nodes.append(rec)
	if node is Spatial:
		rec["transform"] = transform_list(node.transform)
	if node is MeshInstance:
		instances.append(index)
	for child in node.get_children():
		rec["children"].append(nodes.size())
		walk(child, root, index, nodes, instances)
	return index


func mesh_record(mesh, mi):
	var rec = {"name": mesh.resource_name, "path": mesh.resource_path, "class": mesh.get_class(),
			"mode": mesh.blend_shape_mode if mesh is ArrayMesh else -1, "shapes": [], "surfaces": []}
	if mesh is ArrayMesh:
		for i in mesh.get_blend_shape_count():
			rec["shapes"].append(mesh.get_blend_shape_name(i))
	for s in mesh.get_surface_count():
		var arrays = mesh.surface_get_arrays(s)
		var vertices = arrays[Mesh.ARRAY_VERTEX]
		var indices = arrays[Mesh.ARRAY_INDEX]
		var surf = {"primitive": mesh.surface_get_primitive_type(s), "format": mesh.surface_get_format(s),
				"vertices": vertices.size(), "vertex_at": put_pool(vertices),
				"indices": indices.size() if indices != null else 0,
				"index_at": put_pool(indices) if indices != null else -1,
				"material": material_record(mesh.surface_get_material(s)),
				"override": material_record(mi.get_surface_material(s)) if s < mi.get_surface_material_count() else null,
				"shapes_at": [], "shape_vertices": []}
		if mesh is ArrayMesh:
			surf["name"] = mesh.surface_get_name(s)
		for shape in mesh.surface_get_blend_shape_arrays(s):
			var v = shape[Mesh.ARRAY_VERTEX]
			surf["shape_vertices"].append(v.size())
			surf["shapes_at"].append(put_pool(v))
		rec["surfaces"].append(surf)
	return rec


func animation_record(name, anim):
	var rec = {"name": name, "length": anim.length, "loop": anim.loop, "step": anim.step, "tracks": []}
	for t in anim.get_track_count():
		var keys = anim.track_get_key_count(t)
		var times = PoolRealArray()
		for k in keys:
			times.append(anim.track_get_key_time(t, k))
		rec["tracks"].append({"path": str(anim.track_get_path(t)), "type": anim.track_get_type(t),
				"interpolation": anim.track_get_interpolation_type(t), "keys": keys,
				"times_at": put_pool(times)})
	return rec


func run_job(job):
	var record = {"res": job["res"], "loaded": false}
	blob = File.new()
	blob_at = 0
	if blob.open(job["out"] + ".bin", File.WRITE) != OK:
		printerr("pagecurl-dump: cannot write ", job["out"], ".bin")
		return false
	var packed = load(job["res"])
	if packed != null and packed is PackedScene:
		record["loaded"] = true
		fill(record, packed, job)
	blob.close()
	var f = File.new()
	if f.open(job["out"] + ".json", File.WRITE) != OK:
		printerr("pagecurl-dump: cannot write ", job["out"], ".json")
		return false
	f.store_string(to_json(record))
	f.close()
	return record["loaded"]


func fill(record, packed, job):
	var root = packed.instance()
	get_root().add_child(root)
	var nodes = []
	var instances = []
	walk(root, root, -1, nodes, instances)
	record["nodes"] = nodes
	record["instances"] = instances
	var meshes = []
	var mesh_of = {}
	for i in instances:
		var mi = root.get_node(nodes[i]["path"])
		var mesh = mi.mesh
		if mesh == null:
			nodes[i]["mesh"] = -1
			continue
		var id = mesh.get_instance_id()
		if not mesh_of.has(id):
			mesh_of[id] = meshes.size()
			meshes.append(mesh_record(mesh, mi))
		nodes[i]["mesh"] = mesh_of[id]
		var rest = []
		for name in meshes[mesh_of[id]]["shapes"]:
			rest.append(mi.get("blend_shapes/" + name))
		nodes[i]["rest_weights"] = rest
		nodes[i]["global"] = transform_list(mi.global_transform)
	record["meshes"] = meshes
	var players = []
	var animations = []
	for i in nodes.size():
		if nodes[i]["class"] == "AnimationPlayer":
			players.append(i)
			var ap = root.get_node(nodes[i]["path"])
			for name in ap.get_animation_list():
				var rec = animation_record(name, ap.get_animation(name))
				rec["player"] = i
				animations.append(rec)
	record["players"] = players
	record["animations"] = animations
	root.free()
	record["clips"] = []
	for clip in job["clips"]:
		record["clips"].append(play(packed, clip, nodes, instances, meshes))


func play(packed, clip, nodes, instances, meshes):
	var rec = {"name": clip["name"], "times": clip["times"].size(), "played": false}
	var root = packed.instance()
	get_root().add_child(root)
	var ap = null
	for i in nodes.size():
		if nodes[i]["class"] == "AnimationPlayer":
			var candidate = root.get_node(nodes[i]["path"])
			if candidate.has_animation(clip["name"]):
				ap = candidate
				break
	if ap == null:
		root.free()
		return rec
	var shown = []
	for i in instances:
		shown.append(root.get_node(nodes[i]["path"]))
	var names = []
	for i in instances:
		names.append(meshes[nodes[i]["mesh"]]["shapes"] if nodes[i]["mesh"] >= 0 else [])
	ap.assigned_animation = clip["name"]
	var values = PoolRealArray()
	for t in clip["times"]:
		ap.seek(t, true)
		for j in shown.size():
			var mi = shown[j]
			var g = mi.global_transform
			values.append_array(PoolRealArray(transform_list(g)))
			for name in names[j]:
				values.append(mi.get("blend_shapes/" + name))
	rec["played"] = true
	rec["position_after"] = ap.current_animation_position
	rec["values_at"] = put_pool(values)
	rec["values"] = values.size()
	root.free()
	return rec
