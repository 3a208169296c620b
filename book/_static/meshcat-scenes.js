/* Mounts the meshcat scenes of a page (see solutions/scene.py).
 *
 * Each scene fragment pushes {id, commands} onto window.meshcatScenes while the page parses;
 * this script (loaded with `defer`, after _static/meshcat/main.min.js) builds one
 * MeshCat.Viewer per scene, when the scene nears the viewport, and replays its base64
 * msgpack commands. No fetch/XHR: the site
 * must work from file://, where Chromium blocks them.
 */
(function () {
  "use strict";
  var queue = (window.meshcatScenes = window.meshcatScenes || []);

  function bytes(b64) {
    var s = atob(b64);
    var a = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    return a;
  }

  function mount(scene) {
    var pane = document.getElementById(scene.id);
    if (!pane || pane.meshcatViewer) return;
    pane.textContent = "";
    // The viewer assigns window.onload and sizes itself to the window's height: keep the
    // page's handler and size it to its own pane instead.
    var pageOnload = window.onload;
    var viewer = new MeshCat.Viewer(pane);
    window.onload = pageOnload;
    var resize = viewer.set_3d_pane_size.bind(viewer);
    viewer.set_3d_pane_size = function (w, h) {
      resize(w === undefined ? pane.clientWidth : w, h === undefined ? pane.clientHeight : h);
    };
    viewer.set_3d_pane_size();
    scene.commands.forEach(function (c) {
      viewer.handle_command_bytearray(bytes(c));
    });
    viewer.set_3d_pane_size(); // updates the projection, so a camera fov set above applies
    pane.meshcatViewer = viewer;
    pane.setAttribute("data-meshcat-ready", "1");
  }

  // Viewers are built one per animation frame, and only when their pane nears the viewport:
  // building every WebGL viewer of a page at once delays the first scene, and Chromium caps
  // the number of live WebGL contexts.
  var pending = [];
  var scheduled = false;
  function drain() {
    scheduled = false;
    var scene = pending.shift();
    if (scene) mount(scene);
    if (pending.length) schedule();
  }
  function schedule() {
    if (!scheduled) {
      scheduled = true;
      requestAnimationFrame(drain);
    }
  }
  function enqueue(scene) {
    pending.push(scene);
    schedule();
  }
  var observer = null;
  var byId = {};
  if ("IntersectionObserver" in window) {
    observer = new IntersectionObserver(function (entries) {
      entries.forEach(function (e) {
        if (e.isIntersecting && byId[e.target.id]) {
          observer.unobserve(e.target);
          enqueue(byId[e.target.id]);
          delete byId[e.target.id];
        }
      });
    }, { rootMargin: "300px 0px" });
  }
  function add(scene) {
    var pane = document.getElementById(scene.id);
    if (!pane) {
      console.error("meshcat-scenes.js: no element #" + scene.id);
    } else if (observer) {
      byId[scene.id] = scene;
      observer.observe(pane);
    } else {
      enqueue(scene);
    }
  }

  function start() {
    if (typeof MeshCat === "undefined") {
      console.error("meshcat-scenes.js: the MeshCat viewer bundle is not loaded");
      return;
    }
    queue.forEach(add);
    // Scenes registered after start-up (none in a static page, but be safe).
    queue.push = function (scene) {
      Array.prototype.push.call(queue, scene);
      add(scene);
      return queue.length;
    };
  }

  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", start);
  } else {
    start();
  }
})();
