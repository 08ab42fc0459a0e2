/* The blind study page (SignRetarget, review-study export-web).
 *
 * study.js sets window.SIGNRETARGET_STUDY: the study id, per reviewer the stimuli in that
 * reviewer's blind order (neutral names: v/t001.mp4 ...) and the vocabulary for completion.
 * Progress is kept in localStorage with every answer, so a reload or a closed tab resumes at
 * the next trial.  At the end "Download answers" saves one JSON file (format
 * signretarget-web-answers), read back by `signretarget review-import-web`.
 * Keys as in the desktop trial window: R N U answer, Space play again, W word, C comment,
 * P pause; Enter or Escape in a text field gives the keys back.  No network request is made.
 */
(function () {
  "use strict";
  var S = window.SIGNRETARGET_STUDY;
  var PREFIX = "signretarget-web:" + (S && S.study) + ":";
  var HELP = "R recognised \u00b7 N not recognised \u00b7 U unsure \u00b7 Space play again \u00b7 " +
             "W type the word \u00b7 C comment \u00b7 P pause";
  var TOUCH_HELP = "Answer with the buttons; the word and the comment are optional.";
  var $ = function (id) { return document.getElementById(id); };
  var state = null;          // {reviewer, order, answers, started, consent, finished}
  var trial = null;          // the stimulus name on screen, or null
  var replays = 0, spentMs = 0, clockStart = 0, paused = false, firstPlayFailed = false;
  var memory = {};           // fallback when localStorage is unavailable

  function store(k, v) {
    try { if (v === null) localStorage.removeItem(PREFIX + k); else localStorage.setItem(PREFIX + k, v); }
    catch (e) { if (v === null) delete memory[k]; else memory[k] = v; }
  }
  function load(k) {
    try { var v = localStorage.getItem(PREFIX + k); if (v !== null) return v; } catch (e) { /* none */ }
    return Object.prototype.hasOwnProperty.call(memory, k) ? memory[k] : null;
  }
  function save() { store("reviewer:" + state.reviewer, JSON.stringify(state)); store("current", state.reviewer); }

  function show(id) {
    ["intro", "trial", "done"].forEach(function (s) { $(s).hidden = s !== id; });
  }
  function help() {
    return window.matchMedia && window.matchMedia("(hover: none)").matches ? TOUCH_HELP : HELP;
  }
  function nowIso() { return new Date().toISOString(); }

  // ---- start ---------------------------------------------------------------------------------
  function reviewerId(typed) {
    var want = typed.trim().toLowerCase();
    var ids = Object.keys(S.reviewers);
    for (var i = 0; i < ids.length; i++) if (ids[i].toLowerCase() === want) return ids[i];
    return null;
  }

  function resume(id) {
    var raw = load("reviewer:" + id), s = null;
    try { s = raw ? JSON.parse(raw) : null; } catch (e) { s = null; }
    if (!s || s.reviewer !== id || !Array.isArray(s.answers) ||
        JSON.stringify(s.order) !== JSON.stringify(S.reviewers[id])) return null;
    return s;
  }

  function start() {
    var err = $("intro-error");
    if (!$("consent").checked) { err.textContent = "Please tick the box to agree, then start."; return; }
    var id = reviewerId($("reviewer").value);
    if (!id) { err.textContent = "This reviewer id is not part of the study. Use the id you received."; return; }
    err.textContent = "";
    state = resume(id) || {reviewer: id, order: S.reviewers[id].slice(), answers: [], started: nowIso(),
                           consent: nowIso(), finished: ""};
    save();
    next();
  }

  // ---- trials --------------------------------------------------------------------------------
  function next() {
    var k = state.answers.length, n = state.order.length;
    $("word").value = ""; $("comment").value = "";
    if (k >= n) {
      trial = null;
      $("video").pause(); $("video").removeAttribute("src"); $("video").load();
      if (!state.finished) { state.finished = nowIso(); save(); }
      $("done-text").textContent = "All " + n + " trials are answered.";
      show("done");
      return;
    }
    trial = state.order[k];
    $("counter").textContent = "Trial " + (k + 1) + " of " + n;
    $("progress").max = n; $("progress").value = k;
    $("message").textContent = help();
    replays = 0; spentMs = 0; paused = false; firstPlayFailed = false;
    setPaused(false);
    show("trial");
    var v = $("video");
    v.src = S.videos + trial + ".mp4";
    clockStart = performance.now();
    play();
    if (document.activeElement && document.activeElement.blur) document.activeElement.blur();
  }

  function play() {
    var v = $("video");
    try { v.currentTime = 0; } catch (e) { /* not loaded yet */ }
    var shown = trial, p = v.play();
    if (p && p.catch) p.catch(function (e) {
      // blocked by the browser (no autoplay): the reviewer starts it, not counted as a replay;
      // an AbortError only means the next trial's video replaced this one
      if (!e || e.name !== "NotAllowedError" || trial !== shown) return;
      firstPlayFailed = true;
      $("message").textContent = "Tap \u201cPlay again\u201d to play the video.";
    });
  }

  function replay() {
    if (!trial || paused) return;
    if (firstPlayFailed) firstPlayFailed = false; else replays += 1;
    $("message").textContent = help();
    play();
  }

  function answer(kind) {
    if (!trial || paused) return;
    var a = {trial: trial, answer: kind, typed: $("word").value.trim().slice(0, 100),
             comment: $("comment").value.trim().slice(0, 2000), replays: replays,
             response_ms: Math.max(0, Math.round(spentMs + performance.now() - clockStart)), at: nowIso()};
    state.answers.push(a);
    save();
    next();
  }

  function setPaused(on) {
    paused = on;
    var buttons = document.querySelectorAll(".answers button, #replay, #word, #comment");
    for (var i = 0; i < buttons.length; i++) buttons[i].disabled = on;
    $("cover").hidden = !on;
    $("video").style.visibility = on ? "hidden" : "visible";
    $("pause").innerHTML = on ? "Continue <kbd>P</kbd>" : "Pause <kbd>P</kbd>";
  }

  function togglePause() {
    if (!trial) return;
    if (!paused) {
      spentMs += performance.now() - clockStart;
      $("video").pause();
      setPaused(true);
      $("message").textContent = "Paused. Press P or Continue; you may also close this page and come back later.";
    } else {
      setPaused(false);
      clockStart = performance.now();
      $("message").textContent = help();
      play();   // from the start, not counted as a replay
    }
  }

  // ---- answers file --------------------------------------------------------------------------
  function fnv1a(text) {
    var bytes = new TextEncoder().encode(text), h = 0x811c9dc5;
    for (var i = 0; i < bytes.length; i++) { h ^= bytes[i]; h = Math.imul(h, 0x01000193) >>> 0; }
    return ("00000000" + h.toString(16)).slice(-8);
  }

  function answersDocument() {
    var recs = [S.study, state.reviewer, state.order.join(",")];
    state.answers.forEach(function (a) {
      recs.push([a.trial, a.answer, a.typed, a.comment, String(a.replays), String(a.response_ms), a.at].join("\u001f"));
    });
    return {format: "signretarget-web-answers", version: 1, study: S.study, reviewer: state.reviewer,
            order: state.order, started: state.started, finished: state.finished || nowIso(),
            exported: S.exported, consent: state.consent, user_agent: String(navigator.userAgent).slice(0, 1000),
            answers: state.answers, checksum: "fnv1a32:" + fnv1a(recs.join("\u001e"))};
  }

  function download() {
    var name = "answers-" + S.study + "-" + state.reviewer + ".json";
    var blob = new Blob([JSON.stringify(answersDocument(), null, 1) + "\n"], {type: "application/json"});
    var url = URL.createObjectURL(blob);
    var a = document.createElement("a");
    a.href = url; a.download = name;
    document.body.appendChild(a); a.click(); a.remove();
    setTimeout(function () { URL.revokeObjectURL(url); }, 10000);
    $("saved").textContent = "Saved as " + name + " (in your downloads). Send this file to the person who runs the study.";
  }

  function another() {
    store("current", null);
    state = null; trial = null;
    $("reviewer").value = ""; $("consent").checked = false;
    show("intro");
  }

  // ---- keys and taps -------------------------------------------------------------------------
  function onKey(e) {
    if (e.ctrlKey || e.metaKey || e.altKey) return;
    var t = e.target;
    if (t && (t.id === "word" || t.id === "comment")) {
      if (e.key === "Enter" || e.key === "Escape") { e.preventDefault(); t.blur(); }
      return;
    }
    if ($("trial").hidden || !trial) return;
    var k = e.key.length === 1 ? e.key.toLowerCase() : e.key;
    var act = {r: function () { answer("recognised"); }, n: function () { answer("not-recognised"); },
               u: function () { answer("unsure"); }, " ": replay, p: togglePause,
               w: function () { if (!paused) $("word").focus(); },
               c: function () { if (!paused) $("comment").focus(); }}[k];
    if (act) { e.preventDefault(); act(); }
  }

  function init() {
    if (!S || S.format !== "signretarget-web-study") {
      document.body.textContent = "study.js is missing or damaged: this folder cannot run the study.";
      return;
    }
    document.title = S.title; $("title").textContent = S.title;
    var list = $("vocabulary");
    S.vocabulary.forEach(function (w) { var o = document.createElement("option"); o.value = w; list.appendChild(o); });
    $("start").addEventListener("click", start);
    $("reviewer").addEventListener("keydown", function (e) { if (e.key === "Enter") start(); });
    var buttons = document.querySelectorAll(".answers button");
    for (var i = 0; i < buttons.length; i++) {
      buttons[i].addEventListener("click", function (e) { answer(e.currentTarget.getAttribute("data-answer")); });
    }
    $("replay").addEventListener("click", replay);
    $("pause").addEventListener("click", togglePause);
    $("download").addEventListener("click", download);
    $("another").addEventListener("click", another);
    // buttons never keep the focus: Space must play again, never press the last button tapped
    var all = document.querySelectorAll("button");
    for (var j = 0; j < all.length; j++) all[j].addEventListener("mousedown", function (e) { e.preventDefault(); });
    document.addEventListener("keydown", onKey);
    var current = load("current");
    state = current && S.reviewers[current] ? resume(current) : null;
    if (state) { next(); if (trial) $("message").textContent = "Welcome back: you continue where you stopped."; }
    else show("intro");
  }

  init();
})();
