# Godot 3 editor plugin of scripts/clients/godot/godot_check.py.
#
# The editor imports every new source file of the project on start-up, with the
# settings of its .import file. This plugin waits until every file listed in
# res://pagecurl_jobs.json has been through the importer (the editor writes
# res://.import/<file>-<md5 of its res:// path>.md5 after each try, failed or
# not), writes res://pagecurl_imported.json and ends the editor. The Godot 3.2
# server build does not leave its editor on get_tree().quit() or --quit (its main
# loop keeps running), so the plugin ends the process itself, after everything
# the import wrote is on disk.
tool
extends EditorPlugin

const JOBS = "res://pagecurl_jobs.json"
const DONE = "res://pagecurl_imported.json"
# Frames to wait without a scan running once every file is imported.
const SETTLE = 3
# Give up after this many milliseconds (the launcher then reports the files left).
const PATIENCE = 1200000

var files = []
var settled = 0
var started = 0


func _enter_tree():
	started = OS.get_ticks_msec()
	var f = File.new()
	if f.open(JOBS, File.READ) != OK:
		print("pagecurl-import: no ", JOBS)
		return
	var jobs = parse_json(f.get_as_text())
	f.close()
	for job in jobs["jobs"]:
		files.append(job["res"])
	set_process(true)


func _imported(path):
	return Directory.new().file_exists("res://.import/" + path.get_file() + "-" + path.md5_text() + ".md5")


func _process(_delta):
	var fs = get_editor_interface().get_resource_filesystem()
	var waiting = []
	for path in files:
		if not _imported(path):
			waiting.append(path)
	var late = OS.get_ticks_msec() - started > PATIENCE
	if (fs.is_scanning() or waiting.size() > 0) and not late:
		settled = 0
		return
	settled += 1
	if settled < SETTLE and not late:
		return
	var out = File.new()
	out.open(DONE, File.WRITE)
	out.store_string(to_json({"waiting": waiting, "timed_out": late, "msec": OS.get_ticks_msec() - started}))
	out.close()
	print("pagecurl-import: done")
	OS.kill(OS.get_process_id())
