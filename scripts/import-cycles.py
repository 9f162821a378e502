#!/usr/bin/env python3
"""Import cycles between the modules of src/: reads every `use crate::..`/`use super::..` (and
bubbly::.. in the binaries, whose `crate::` is the binary's own root: src/bin/NAME is module
bin::NAME), maps it to the longest module prefix, and prints the strongly connected
components with more than one module (an edge from a module to its own ancestor, e.g. a child
importing its parent's error type, is not counted). Run from the repository root:
`python3 scripts/import-cycles.py`; exits 1 if there is a cycle."""
import re,os,sys
# module path of each file
mods={}
# the crate root each file's `crate::` names: the library's, or its binary's (src/bin/NAME/...)
roots={}
for root,_,fs in os.walk('src'):
    for f in fs:
        if not f.endswith('.rs'): continue
        p=os.path.join(root,f)
        if p.startswith('src/bin/'):
            parts=p[len('src/bin/'):-3].split('/'); name='bin::'+'::'.join(x for x in parts if x not in('main','mod'))
            roots[p]=['bin',parts[0]]
        else:
            parts=p[4:-3].split('/'); parts=[x for x in parts if x not in ('mod','lib')]
            name='::'.join(parts) or 'crate'
        mods[p]=name
names=set(mods.values())
edges={}
for p,m in mods.items():
    s=open(p).read()
    s=re.sub(r'//.*','',s)
    tgt=set()
    base=m.split('::')
    for u in re.findall(r'\buse\s+([^;]+);',s)+re.findall(r'\b((?:crate|super|bubbly)(?:::\w+)+)',s):
        u=u.strip().replace(' ','').replace('\n','')
        for path in re.split(r'[{},]',u):
            pass
        head=re.match(r'((?:crate|super|self|bubbly)(?:::\w+)*)',u)
        if not head: continue
        segs=head.group(1).split('::')
        if segs[0]=='crate': abs_=roots.get(p,[])+segs[1:]
        elif segs[0]=='bubbly': abs_=segs[1:]
        elif segs[0]=='super':
            cur=base[:-1] if not p.endswith('mod.rs') else base[:-1]
            # file module: super = parent
            k=0
            cur=base[:]
            while k<len(segs) and segs[k]=='super':
                cur=cur[:-1]; k+=1
            abs_=cur+segs[k:]
        else: continue
        # longest prefix that is a module
        for L in range(len(abs_),0,-1):
            cand='::'.join(abs_[:L])
            if cand in names:
                if cand!=m and not m.startswith(cand+'::') : tgt.add(cand)
                break
    edges[m]=tgt
# SCCs (Tarjan)
idx={};low={};st=[];on=set();sccs=[];i=[0]
sys.setrecursionlimit(10000)
def sc(v):
    idx[v]=low[v]=i[0];i[0]+=1;st.append(v);on.add(v)
    for w in edges.get(v,()):
        if w not in idx: sc(w); low[v]=min(low[v],low[w])
        elif w in on: low[v]=min(low[v],idx[w])
    if low[v]==idx[v]:
        c=[]
        while True:
            w=st.pop();on.discard(w);c.append(w)
            if w==v:break
        if len(c)>1: sccs.append(c)
for v in edges:
    if v not in idx: sc(v)
print("modules:", len(edges), "cycles:", sccs)
sys.exit(1 if sccs else 0)
