// The compare form's pickers (CompareFormPage, src/serve/archive_page.cc):
// the field before each list of takes filters it as one types. Every word
// typed must appear in a take's label (its id, path, piece, performer and
// style; case ignored); the other takes and the groups left empty are
// hidden, a hidden choice gives way to the first shown, and the list says
// how many are shown. Without this script the lists work as they are.
(function () {
  'use strict';

  function setUp(input) {
    var select = document.getElementById(input.getAttribute('data-for'));
    if (!select) return;
    var placeholder = select.querySelector('option[value=""]');
    var placeholderText = placeholder ? placeholder.textContent : '';
    var options = Array.prototype.filter.call(select.options, function (o) {
      return o.value !== '';
    });
    var labels = options.map(function (o) {
      return o.textContent.toLowerCase();
    });

    function apply() {
      var words = input.value.toLowerCase().split(/\s+/).filter(Boolean);
      var shown = 0;
      var first = null;
      options.forEach(function (o, i) {
        var keep = words.every(function (w) {
          return labels[i].indexOf(w) >= 0;
        });
        o.hidden = !keep;
        o.disabled = !keep;
        if (keep) {
          shown += 1;
          if (!first) first = o;
        }
      });
      Array.prototype.forEach.call(select.querySelectorAll('optgroup'),
        function (g) {
          g.hidden = !Array.prototype.some.call(g.children, function (o) {
            return !o.hidden;
          });
        });
      var chosen = select.options[select.selectedIndex];
      if (chosen && chosen.hidden && first) first.selected = true;
      if (placeholder) {
        placeholder.textContent = words.length ?
          shown + ' of ' + options.length + ' takes match' : placeholderText;
      }
      select.setAttribute('data-shown', String(shown));
    }

    input.hidden = false;
    input.addEventListener('input', apply);
    input.addEventListener('keydown', function (e) {
      if (e.key === 'Enter') {  // Enter picks the first match, not submit
        e.preventDefault();
        select.focus();
      }
    });
    apply();
  }

  Array.prototype.forEach.call(
    document.querySelectorAll('input.pick-filter'), setUp);
})();
