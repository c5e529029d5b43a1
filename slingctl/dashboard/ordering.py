"""The page applies the answers of its callbacks in the order it asked for them.

dash-renderer (4.5) may apply the answer of an earlier call of a callback *after* the answer of
a later call of the same callback, when the earlier one is slower: five quick slider steps and
a slow launch of the fourth leave the page showing the fourth design, not the fifth. Its
de-duplication of overlapping calls does not catch a call that is already waiting for the
server (reproduced in ``tests/test_dashboard_browser.py`` by holding one launch on the server).

The renderer's request hooks (:func:`renderer_hooks`, ``dash.Dash(hooks=...)``) number every
request when the page sends it. When an answer arrives they drop it whole if the answer of a
later request that set the *whole* output (the page's design store: a redraw) has been applied,
and otherwise each output that the answer of a later request has already set: the later value
stays. Outputs the later answer left alone are applied, so a refused box (whose answer sets
only the refusal message and the boxes' classes) does not stop the views of the accepted
design asked for just before it from being drawn. ``window.slingctlAnswers.dropped`` counts
the dropped outputs.
"""

from __future__ import annotations

#: ``request_pre``: number the request (the hooks' shared state is made here, once).
REQUEST_PRE = """(() => {
    const answers = window.slingctlAnswers = {asked: new WeakMap(), next: 0, set: {},
                                              dropped: 0};
    return (payload) => { answers.asked.set(payload, ++answers.next); };
})()"""

#: ``request_post``: drop the outputs of an answer that a later request's answer has set (all
#: of them once a later answer set the output %(whole)r). A multi-output answer is
#: ``{component id: {property: value}}``; a single-output one is ``{props: {property: value}}``
#: for the component of ``payload.output``.
REQUEST_POST = """(payload, response) => {
    const answers = window.slingctlAnswers, order = answers.asked.get(payload);
    if (order === undefined || !response) return;
    const multi = payload.output.startsWith('..');
    const single = payload.output.slice(0, payload.output.lastIndexOf('.'));
    const superseded = (answers.set[%(whole)r] || 0) > order;
    for (const id of Object.keys(response)) {
        const props = response[id] || {};
        for (const prop of Object.keys(props)) {
            const key = (multi ? id : single) + '.' + prop.split('@')[0];
            if (superseded || (answers.set[key] || 0) > order) {
                delete props[prop];
                answers.dropped += 1;
            } else {
                answers.set[key] = order;
            }
        }
        if (multi && !Object.keys(props).length) delete response[id];
    }
}"""


def renderer_hooks(whole: str) -> dict:
    """The ``hooks`` of a ``dash.Dash`` whose answers are applied in the order asked for.

    Parameters
    ----------
    whole : str
        ``"<component id>.<property>"`` of the output that marks a complete answer: an older
        answer is dropped whole once a later answer that set it has been applied.

    Returns
    -------
    dict
        ``{"request_pre": ..., "request_post": ...}`` (JavaScript functions).
    """
    return {"request_pre": REQUEST_PRE, "request_post": REQUEST_POST % {"whole": whole}}
