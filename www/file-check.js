// Module scripts do not load from file:// (the browser blocks them), so say
// what to do. A classic script: it runs where the module cannot.
if (location.protocol === 'file:') {
  const status = document.getElementById('status');
  const code = (t) => Object.assign(document.createElement('code'), { textContent: t });
  const bold = (t) => Object.assign(document.createElement('b'), { textContent: t });
  status.replaceChildren('This page needs a web server: run ', code('scripts/serve.sh'),
    ' and open the address it prints, or open ', bold('eppo.html'), ' from the offline build (', code('scripts/dist.sh'),
    '), which works from a USB stick with no server.');
  status.className = 'error';
}
